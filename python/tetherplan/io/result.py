"""Result files, format "tetherplan.result/1" (SPEC §11): self-contained, so
that `tetherplan check` needs nothing but the file and the URDF it names.
Same task and seed give the same file apart from the timing fields
(summary.planning_time)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ..errors import TaskError
from ..planners.types import Plan
from .versioned_json import read_versioned_json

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
            "phase": s.phase, "both_hands": s.both_hands, "placement": s.placement,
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
        "tool": {"name": cell.tool.name, "mass": cell.tool.mass, "center_of_mass": _list(cell.tool.center_of_mass),
                 "tail": _list(cell.tool.tail), "tail_normal": _list(cell.tool.tail_normal),
                 "shapes": [_shape(s) for s in cell.tool.shapes], "offsets": [_list(o) for o in cell.tool.offsets]},
        "cable": {"mode": cell.cable_mode, "anchor": _list(cell.anchor), "radius": cell.cable_radius,
                  "length": cell.cable_length, "slack_model": cell.slack_model},
        "grasps": [{"arm": g.arm, "tool_in_tcp": _list(g.tool_in_tcp), "beta": g.beta, "u": _list(g.u)}
                   for g in plan.grasps],
        # Where the tool is put down on the table (states name them by index).
        "placements": [{"pose": _list(p.pose), "face": p.face, "yaw": p.yaw, "margin": p.margin}
                       for p in plan.placements],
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
            # O+C: whether the cable arm still holds the slider at the last
            # state (a last goal whose straightened cable would run through
            # the tool leaves no clear release).
            "slider_held_at_end": bool(plan.states and plan.states[-1].slider_arm),
            "states": len(states),
            "planning_time": {k: round(v, 6) for k, v in sorted(plan.stage_seconds.items())},
            "counts": dict(sorted(plan.counts.items())),
            "seed": task.seed,
        },
    }


def write_result(result: dict, path) -> Path:
    """Write the file whole or not at all: into a temporary file beside it,
    then renamed over it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(json.dumps(result, indent=1, sort_keys=False) + "\n")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def read_result(path) -> dict:
    return read_versioned_json(path, "result", FORMAT)


def without_timing(result: dict) -> dict:
    """The result with its timing fields removed, for determinism checks."""
    out = json.loads(json.dumps(result))
    for key in TIMING_KEYS:
        out["summary"].pop(key, None)
    return out


# ---------------------------------------------------------------------------
# Validation of a result file before a checker or a replay uses it


def _where(parts) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


class _Fields:
    """Type and shape checks of one result file, each failure a TaskError
    naming the file, the field's path and what was expected."""

    def __init__(self, display: str):
        self.display = display

    def fail(self, parts, message):
        raise TaskError(f"{self.display}: {_where(parts)}: {message}")

    def get(self, d, parts, key, kind=dict, optional=False):
        if not isinstance(d, dict) or key not in d:
            if optional:
                return None
            self.fail(tuple(parts) + (key,), "missing")
        value = d[key]
        if value is None and optional:
            return None
        names = {dict: "a mapping", list: "a list", str: "a string", bool: "true or false"}
        if kind is not None and (not isinstance(value, kind) or (kind is not bool and isinstance(value, bool))):
            self.fail(tuple(parts) + (key,), f"expected {names.get(kind, kind.__name__)}, got {repr(value)[:60]}")
        return value

    def number(self, value, parts):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(parts, f"expected a number, got {repr(value)[:60]}")
        return float(value)

    def array(self, value, parts, shape):
        """Numbers of the given shape (None in shape: any length >= 1)."""
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            self.fail(parts, f"expected numbers of shape {shape}, got {repr(value)[:60]}")
        if arr.ndim != len(shape) or any(n is not None and n != m for n, m in zip(shape, arr.shape)) \
                or any(m == 0 for m in arr.shape) or _has_bool(value):
            self.fail(parts, f"expected numbers of shape {tuple('N' if n is None else n for n in shape)}, "
                             f"got {repr(value)[:60]}")
        return arr


def _has_bool(value) -> bool:
    if isinstance(value, bool):
        return True
    if isinstance(value, (list, tuple)):
        return any(_has_bool(v) for v in value)
    return False


def _urdf_problem(path: str) -> str | None:
    """None when `path` is a readable URDF (XML with a <robot> root)."""
    import xml.etree.ElementTree as ET

    p = Path(path)
    if not p.is_file():
        return f"URDF not found: {path}"
    try:
        root = ET.parse(p).getroot()
    except ET.ParseError as exc:
        return f"{path} is not a URDF (XML parse error: {exc})"
    except (OSError, UnicodeDecodeError) as exc:
        return f"cannot read {path}: {exc}"
    if root.tag != "robot":
        return f"{path} is not a URDF (the XML root is <{root.tag}>, expected <robot>)"
    return None


def _object_fields(f: _Fields, obj, parts):
    shapes = f.get(obj, parts, "shapes", list)
    offsets = f.get(obj, parts, "offsets", list)
    if not shapes or len(offsets) != len(shapes):
        f.fail(parts + ("offsets",), f"expected one 4x4 offset per shape ({len(shapes)} shapes)")
    for i, s in enumerate(shapes):
        sp = parts + ("shapes", i)
        kind = f.get(s, sp[:-1] + (i,), "kind", str)
        if kind in ("mesh", "convex"):
            f.array(f.get(s, sp, "vertices", list), sp + ("vertices",), (None, 3))
            tri = f.array(f.get(s, sp, "triangles", list), sp + ("triangles",), (None, 3))
            if np.any(tri != np.round(tri)) or tri.min() < 0 or tri.max() >= len(s["vertices"]):
                f.fail(sp + ("triangles",), "expected vertex indices")
        elif kind in ("box", "cylinder", "sphere"):
            f.array(f.get(s, sp, "dims", list), sp + ("dims",), (3,))
        else:
            f.fail(sp + ("kind",), f"expected box, cylinder, sphere, mesh or convex, got {kind!r}")
        f.array(offsets[i], parts + ("offsets", i), (4, 4))


def validate_result(data: dict, display: str = "<result>") -> None:
    """Check every field `tetherplan check` and `tetherplan sim` read, before
    they read it: types and shapes, the arms' joint counts, indices in range,
    and that robot.urdf_path exists and is a URDF. Values (NaN, limits,
    continuity, collisions) are the checker's; this only makes sure they
    can be looked at. Raises TaskError naming the field."""
    f = _Fields(display)
    if not isinstance(data, dict):
        f.fail((), "expected a JSON object")
    f.get(data, (), "planner", str)
    joint_names = _robot_fields(f, f.get(data, (), "robot", dict))
    tool = _cell_fields(f, data)
    _task_fields(f, f.get(data, (), "task", dict))
    grasps, placements = _grasp_and_placement_fields(f, data, tool)
    summary = f.get(data, (), "summary", dict)
    f.get(summary, ("summary",), "success", bool)
    for key in ("max_acc_deg", "mean_acc_deg"):
        if summary.get(key) is not None:
            f.number(summary[key], ("summary", key))
    _state_fields(f, f.get(data, (), "states", list), joint_names, len(grasps), len(placements))


def _robot_fields(f: _Fields, robot) -> dict:
    """The result's robot section; returns its joint names per arm."""
    r = ("robot",)
    urdf = f.get(robot, r, "urdf_path", str)
    problem = _urdf_problem(urdf)
    if problem:
        f.fail(r + ("urdf_path",), problem)
    description = f.get(robot, r, "description", str)
    if not Path(description).is_file():
        f.fail(r + ("description",), f"robot description not found: {description}")
    joint_names = f.get(robot, r, "joint_names", dict)
    for arm in ("right", "left"):
        names = f.get(joint_names, r + ("joint_names",), arm, list)
        if not names or not all(isinstance(n, str) for n in names):
            f.fail(r + ("joint_names", arm), "expected a non-empty list of joint names")
    tcp = f.get(robot, r, "tcp_links", dict)
    for arm in ("right", "left"):
        f.get(tcp, r + ("tcp_links",), arm, str)
    values = f.get(robot, r, "joint_values", dict)
    for k, v in values.items():
        f.number(v, r + ("joint_values", k))
    for i, pair in enumerate(f.get(robot, r, "allowed_collisions", list)):
        if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(x, str) for x in pair)):
            f.fail(r + ("allowed_collisions", i), f"expected a pair of names, got {repr(pair)[:60]}")
    touch = f.get(robot, r, "touch_links", dict)
    for arm, links in touch.items():
        if not isinstance(links, list) or not all(isinstance(x, str) for x in links):
            f.fail(r + ("touch_links", arm), "expected a list of link names")
    f.number(f.get(robot, r, "resolution", None), r + ("resolution",))
    home = f.get(robot, r, "home", dict)
    for arm in ("right", "left"):
        f.array(f.get(home, r + ("home",), arm, list), r + ("home", arm), (len(joint_names[arm]),))

    return joint_names


def _cell_fields(f: _Fields, data) -> dict:
    """The tool, slider and cable sections; returns the tool's."""
    tool = f.get(data, (), "tool", dict)
    _object_fields(f, tool, ("tool",))
    f.array(f.get(tool, ("tool",), "tail", list), ("tool", "tail"), (3,))
    f.array(f.get(tool, ("tool",), "tail_normal", list), ("tool", "tail_normal"), (3,))
    if tool.get("center_of_mass") is not None:
        f.array(tool["center_of_mass"], ("tool", "center_of_mass"), (3,))
    slider = f.get(data, (), "slider", dict, optional=True)
    if slider is not None:
        _object_fields(f, slider, ("slider",))
    cable = f.get(data, (), "cable", dict)
    if cable.get("mode") not in ("balancer", "fixed"):
        f.fail(("cable", "mode"), f"expected balancer or fixed, got {cable.get('mode')!r}")
    f.array(f.get(cable, ("cable",), "anchor", list), ("cable", "anchor"), (3,))
    for key in ("radius", "length"):
        f.number(f.get(cable, ("cable",), key, None), ("cable", key))

    return tool


def _task_fields(f: _Fields, task) -> None:
    t = ("task",)
    for key in ("initial_tool_pose",):
        _pose_fields(f, f.get(task, t, key, dict), t + (key,))
    goals = f.get(task, t, "goals", list)
    for i, g in enumerate(goals):
        _pose_fields(f, g, t + ("goals", i))
    for i, o in enumerate(f.get(task, t, "obstacles", list, optional=True) or []):
        op = t + ("obstacles", i)
        if not isinstance(o, dict):
            f.fail(op, "expected an obstacle mapping")
        f.get(o, op, "name", str)
        kind = o.get("type", "box")
        f.array(f.get(o, op, "center", list), op + ("center",), (3,))
        if kind == "box":
            f.array(f.get(o, op, "size", list), op + ("size",), (3,))
        elif kind in ("cylinder", "sphere"):
            f.number(f.get(o, op, "radius", None), op + ("radius",))
            if kind == "cylinder":
                f.number(f.get(o, op, "length", None), op + ("length",))
        else:
            f.fail(op + ("type",), f"expected box, cylinder or sphere, got {kind!r}")
        if "yaw" in o:
            f.number(o["yaw"], op + ("yaw",))
    f.get(task, t, "cable", dict)
    f.array(f.get(task["cable"], t + ("cable",), "anchor", list), t + ("cable", "anchor"), (3,))
    planner = f.get(task, t, "planner", dict)
    f.number(f.get(planner, t + ("planner",), "resolution", None), t + ("planner", "resolution"))



def _grasp_and_placement_fields(f: _Fields, data, tool) -> tuple[list, list]:
    grasps = f.get(data, (), "grasps", list)
    for i, g in enumerate(grasps):
        gp = ("grasps", i)
        if f.get(g, gp, "arm", str) not in ("right", "left"):
            f.fail(gp + ("arm",), f"expected right or left, got {g['arm']!r}")
        f.array(f.get(g, gp, "tool_in_tcp", list), gp + ("tool_in_tcp",), (4, 4))
        f.number(f.get(g, gp, "beta", None), gp + ("beta",))
        f.array(f.get(g, gp, "u", list), gp + ("u",), (3,))

    placements = f.get(data, (), "placements", list, optional=True) or []
    for i, pl in enumerate(placements):
        pp = ("placements", i)
        f.array(f.get(pl, pp, "pose", list), pp + ("pose",), (4, 4))
        f.number(f.get(pl, pp, "margin", None), pp + ("margin",))
    if placements and tool.get("center_of_mass") is None:
        f.fail(("tool", "center_of_mass"), "missing: a plan that puts the tool down must say where its mass is")
    return grasps, placements


def _state_fields(f: _Fields, states, joint_names: dict, grasp_count: int, placement_count: int) -> None:
    for i, s in enumerate(states):
        sp = ("states", i)
        if not isinstance(s, dict):
            f.fail(sp, "expected a state mapping")
        for arm in ("right", "left"):
            f.array(f.get(s, sp, f"q_{arm}", list), sp + (f"q_{arm}",), (len(joint_names[arm]),))
        f.array(f.get(s, sp, "tool_pose", list), sp + ("tool_pose",), (4, 4))
        f.array(f.get(s, sp, "cable", list), sp + ("cable",), (None, 3))
        if len(s["cable"]) < 2:
            f.fail(sp + ("cable",), "expected at least 2 points (T to the anchor)")
        for key in ("bending", "phi_unwrapped", "acc", "acc_ee", "acc_tool"):
            f.number(f.get(s, sp, key, None), sp + (key,))
        for key in ("holding_arm", "slider_arm"):
            if s.get(key) not in (None, "right", "left"):
                f.fail(sp + (key,), f"expected right, left or null, got {s.get(key)!r}")
        grasp = s.get("grasp")
        if grasp is not None and (isinstance(grasp, bool) or not isinstance(grasp, int)
                                  or not 0 <= grasp < grasp_count):
            f.fail(sp + ("grasp",), f"expected null or an index into grasps (0 to {grasp_count - 1}), got {grasp!r}")
        if s.get("holding_arm") is not None and grasp is None:
            f.fail(sp + ("grasp",), "expected the index of the grasp of the hand holding the tool, got null")
        if s.get("slider") is not None:
            f.array(s["slider"], sp + ("slider",), (3,))
        if s.get("slider_pose") is not None:
            f.array(s["slider_pose"], sp + ("slider_pose",), (4, 4))
        placement = s.get("placement")
        if placement is not None and (isinstance(placement, bool) or not isinstance(placement, int)
                                      or not 0 <= placement < placement_count):
            f.fail(sp + ("placement",), f"expected null or an index into placements (0 to {placement_count - 1}), "
                                        f"got {placement!r}")
        if placement is not None and s.get("holding_arm") is not None:
            f.fail(sp + ("placement",), "expected null while a hand holds the tool")
        f.get(s, sp, "collisions", list)
        f.get(s, sp, "phase", str, optional=True)


def _pose_fields(f: _Fields, d, parts):
    if not isinstance(d, dict):
        f.fail(parts, "expected a pose mapping {position, quaternion}")
    f.array(f.get(d, parts, "position", list), parts + ("position",), (3,))
    q = f.array(f.get(d, parts, "quaternion", list), parts + ("quaternion",), (4,))
    if np.all(np.isfinite(q)) and not np.linalg.norm(q) > 1e-9:
        f.fail(parts + ("quaternion",), f"expected a non-zero quaternion, got {d['quaternion']!r}")
