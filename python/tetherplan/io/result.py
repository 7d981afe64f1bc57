"""Result files, format "tetherplan.result/1" (SPEC §11): self-contained, so
that `tetherplan check` needs nothing but the file and the URDF it names.
Same task and seed give the same file apart from the timing fields
(summary.planning_time)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import TaskError
from ..planners.types import Plan

FORMAT = "tetherplan.result/1"
TIMING_KEYS = ("planning_time",)


def _list(a):
    return None if a is None else np.asarray(a, dtype=float).tolist()


def _shape(shape: dict) -> dict:
    out = {"kind": shape["kind"]}
    for key in ("dims", "vertices", "triangles"):
        if key in shape:
            out[key] = np.asarray(shape[key]).tolist()
    return out


def file_arms(robot) -> dict[str, str]:
    """Which of the robot's arms each of the file's fields q_right / q_left
    holds: the arms of those names, or else the robot's two arms in order."""
    if set(robot.arms) == {"right", "left"}:
        return {"q_right": "right", "q_left": "left"}
    if len(robot.arms) != 2:
        raise TaskError(f"robot {robot.name}: {FORMAT} holds two arms, the robot has {list(robot.arms)}")
    return {"q_right": robot.arms[0], "q_left": robot.arms[1]}


def arm_fields(result: dict) -> dict[str, str]:
    """A result file's arms (its robot's, in order) and the state field
    (`q_right` / `q_left`) holding each: `file_arms` read back."""
    arms = list(result["robot"]["joint_names"])
    if set(arms) == {"right", "left"}:
        return {arm: f"q_{arm}" for arm in arms}
    return dict(zip(arms, ("q_right", "q_left")))


def result_dict(plan: Plan, task, cell) -> dict:
    robot = cell.robot
    acc = plan.acc
    fields = file_arms(robot)
    states = []
    for s in plan.states:
        states.append({
            **{key: _list(s.q[arm]) for key, arm in fields.items()},
            "tool_pose": _list(s.tool_pose), "holding_arm": s.holding_arm, "grasp": s.grasp,
            "slider": _list(s.slider), "slider_pose": _list(s.slider_pose), "slider_arm": s.slider_arm,
            "cable": _list(s.cable),
            "bending": s.bending, "phi_unwrapped": s.phi_unwrapped,
            "acc": s.acc, "acc_ee": s.acc_ee, "acc_tool": s.acc_tool,
            "phase": s.phase, "both_hands": s.both_hands,
            "collisions": s.collisions, "cable_contacts": s.cable_contacts,
        })
    return {
        "format": FORMAT,
        "planner": plan.planner,
        "task": task.to_dict(),
        "robot": {
            "name": robot.name,
            "description": str(robot.description.path),
            "urdf_path": robot.urdf_path,
            "tcp_links": {arm: robot.tcp_link(arm) for arm in robot.arms},
            "joint_names": {arm: robot.joint_names(arm) for arm in robot.arms},
            "fixed_joints": robot.fixed_joints,
            "planning_limits": {arm: [_list(lim) for lim in robot.limits(arm)] for arm in robot.arms},
            "joint_values": dict(zip(robot.core.movable_joint_names(), robot.full_configuration().tolist())),
            "allowed_collisions": [list(p) for p in robot.allowed_collisions()],
            "touch_links": {arm: list(robot.gripper(arm).finger_links + robot.gripper(arm).body_links)
                            for arm in robot.arms if robot.gripper(arm)},
            "resolution": task.planner["resolution"],
            "home": {arm: _list(robot.home(arm)) for arm in robot.arms},
        },
        "slider": {"name": cell.slider.name, "mass": cell.slider.mass, "shapes": [_shape(s) for s in cell.slider.shapes],
                   "offsets": [_list(o) for o in cell.slider.offsets]},
        "tool": {"name": cell.tool.name, "mass": cell.tool.mass, "tail": _list(cell.tool.tail), "tail_normal": _list(cell.tool.tail_normal),
                 "shapes": [_shape(s) for s in cell.tool.shapes], "offsets": [_list(o) for o in cell.tool.offsets]},
        "cable": {"mode": cell.cable_mode, "anchor": _list(cell.anchor), "radius": cell.cable_radius,
                  "length": cell.cable_length},
        "grasps": [{"arm": g.arm, "tool_in_tcp": _list(g.tool_in_tcp), "beta": g.beta, "u": _list(g.u)}
                   for g in plan.grasps],
        "states": states,
        "summary": {
            "success": plan.success,
            "failure_reason": plan.failure_reason,
            "max_acc_deg": float(np.degrees(acc.max())) if len(acc) else None,
            "mean_acc_deg": float(np.degrees(acc.mean())) if len(acc) else None,
            # Up to the release of the slider, if any: once let go, the cable
            # snaps back to T -> B and shows the tool's own bending again.
            "max_acc_deg_before_release": (float(np.degrees(max(
                (s.acc for s in plan.states if s.phase != "release"), default=0.0))) if len(acc) else None),
            "states": len(states),
            "planning_time": {k: round(v, 6) for k, v in sorted(plan.stage_seconds.items())},
            "counts": dict(sorted(plan.counts.items())),
            "seed": task.seed,
        },
    }


def write_result(result: dict, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=1, sort_keys=False) + "\n")
    return path


def read_result(path) -> dict:
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise TaskError(f"{path}: result file not found") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise TaskError(f"{path}: not a JSON result file: {exc}") from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise TaskError(f"{path}: format: expected {FORMAT!r}, got {data.get('format') if isinstance(data, dict) else data!r}")
    return data


def without_timing(result: dict) -> dict:
    """The result with its timing fields removed, for determinism checks."""
    out = json.loads(json.dumps(result))
    for key in TIMING_KEYS:
        out["summary"].pop(key, None)
    return out
