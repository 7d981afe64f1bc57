"""`tetherplan check`: re-validate a result file along code paths that the
planners do not use — a NumPy forward kinematics read straight from the URDF
(urdf_fk.py), PyBullet for collisions, and the NumPy statement of A_cc
(acc_reference.py) — and list everything that is wrong."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import TaskError
from ..geometry.bounds import coordinate_problem, size_problem
from ..io.result import validate_result
from ..cable.rope import length_allowance, slack_model
from .acc_reference import reference_acc
from .bullet_world import PARKED, TABLE_TOP, bullet_world, quat
from .placement_check import check_placements
from .urdf_fk import UrdfReference

POSE_TOLERANCE = 1e-6
ACC_TOLERANCE = 1e-6
PENETRATION_TOLERANCE = 1e-3   # PyBullet contacts deeper than this count


@dataclass
class CheckReport:
    problems: list[str] = field(default_factory=list)
    checked: dict[str, int] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.problems

    def add(self, message: str, limit: int = 200):
        if len(self.problems) < limit:
            self.problems.append(message)


def _arrays(result, key):
    return np.array([s[key] for s in result["states"]], dtype=float)


def _limits_from_description(result):
    """Planning limits re-derived from the robot description and the URDF
    XML (not the limits the file states about itself)."""
    import xml.etree.ElementTree as ET

    import yaml

    robot = result["robot"]
    doc = yaml.safe_load(open(robot["description"]))
    margin = float(doc.get("planning_limit_margin", 0.0))
    joints = {j.get("name"): j for j in ET.parse(robot["urdf_path"]).getroot().findall("joint")}
    out = {}
    for arm, names in robot["joint_names"].items():
        lo, hi = [], []
        for name in names:
            j = joints[name]
            if j.get("type") == "continuous":
                lo.append(-np.pi)
                hi.append(np.pi)
                continue
            limit = j.find("limit")
            m = margin if j.get("type") == "revolute" else 0.0
            lo.append(float(limit.get("lower")) + m)
            hi.append(float(limit.get("upper")) - m)
        out[arm] = (np.array(lo), np.array(hi))
    return out


def check_finite(result, report):
    for i, s in enumerate(result["states"]):
        for key in ("q_right", "q_left", "tool_pose", "cable", "acc", "bending", "phi_unwrapped"):
            if not np.all(np.isfinite(np.asarray(s[key], dtype=float))):
                report.add(f"state {i}: {key} contains NaN or inf")
    for key in ("max_acc_deg", "mean_acc_deg"):
        v = result["summary"].get(key)
        if not isinstance(v, (int, float)) or not np.isfinite(v):
            report.add(f"summary: {key} is {v!r}, expected a finite number")


def check_bounds(result, report):
    """The world is one the planner can represent: every coordinate and size
    of the task echo, the objects and the states within the work cell's
    scale (geometry/bounds.py, the limits the task reader applies)."""
    task = result["task"]
    points = [("task.cable.anchor", task["cable"]["anchor"]), ("cable.anchor", result["cable"]["anchor"]),
              ("task.initial_tool_pose.position", task["initial_tool_pose"]["position"]),
              ("tool.tail", result["tool"]["tail"])]
    points += [(f"task.goals[{i}].position", g["position"]) for i, g in enumerate(task["goals"])]
    sizes = [("cable.radius", result["cable"]["radius"])]
    if result["cable"]["mode"] == "fixed":
        sizes.append(("cable.length", result["cable"]["length"]))
    for i, o in enumerate(task.get("obstacles", [])):
        points.append((f"task.obstacles[{i}].center", o["center"]))
        for key in ("size", "radius", "length"):
            if key in o:
                sizes.append((f"task.obstacles[{i}].{key}", o[key]))
    for which in ("tool", "slider"):
        for i, shape in enumerate((result.get(which) or {}).get("shapes", [])):
            if "vertices" in shape:
                points.append((f"{which}.shapes[{i}].vertices", shape["vertices"]))
            else:
                dims = [d for d in shape["dims"] if d != 0.0]
                sizes.append((f"{which}.shapes[{i}].dims", dims))
    for key, value in points:
        problem = coordinate_problem(value)
        if problem:
            report.add(f"{key}: {problem}")
    for key, value in sizes:
        problem = size_problem(value)
        if problem:
            report.add(f"{key}: {problem}")
    for i, st in enumerate(result["states"]):
        for key in ("tool_pose", "cable", "slider"):
            if st.get(key) is None:
                continue
            value = np.asarray(st[key], float)
            problem = coordinate_problem(value[:3, 3] if key == "tool_pose" else value)
            if problem:
                report.add(f"state {i}: {key}: {problem}")
                break


def check_task(result, report):
    """The plan does what the task asks: it starts at home with the tool at
    its start pose, the tool rests until grasped, and it reaches every goal
    in order."""
    task, robot, states = result["task"], result["robot"], result["states"]
    for arm in ("right", "left"):
        home = np.asarray(robot["home"][arm])
        if np.abs(np.asarray(states[0][f"q_{arm}"]) - home).max() > 1e-9:
            report.add(f"state 0: the {arm} arm does not start at home")
    start = _pose_of(task["initial_tool_pose"])
    for i, s in enumerate(states):
        # A tool put down on the table rests at its placement (check_placements).
        if s["holding_arm"] is None and s.get("placement") is None and \
                np.abs(np.asarray(s["tool_pose"]) - start).max() > POSE_TOLERANCE:
            report.add(f"state {i}: the tool is not held but not at its start pose or a table placement either")
            break
    i = 0
    for goal in task["goals"]:
        target = _pose_of(goal)
        while i < len(states) and not (states[i]["holding_arm"] is not None and
                                        np.abs(np.asarray(states[i]["tool_pose"]) - target).max() < 1e-4):
            i += 1
        if i == len(states):
            report.add(f"goal {goal.get('name')}: the tool never reaches it (in order)")
            return
    report.checked["goals"] = len(task["goals"])


def _pose_of(d):
    from scipy.spatial.transform import Rotation

    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_quat(d["quaternion"]).as_matrix()
    pose[:3, 3] = d["position"]
    return pose


def check_limits_and_continuity(result, report):
    robot = result["robot"]
    limits = _limits_from_description(result)
    resolution = float(result["task"]["planner"]["resolution"])
    if abs(resolution - robot["resolution"]) > 1e-12:
        report.add(f"robot.resolution {robot['resolution']} differs from the task's {resolution}")
    for arm in ("right", "left"):
        q = _arrays(result, f"q_{arm}")
        lo, hi = limits[arm]
        bad = np.argwhere((q < lo - 1e-9) | (q > hi + 1e-9))
        for i, j in bad[:10]:
            report.add(f"state {i}: {robot['joint_names'][arm][j]} = {q[i, j]:.6f} outside the planning limits "
                       f"[{lo[j]:.6f}, {hi[j]:.6f}]")
        if len(q) > 1:
            steps = np.abs(np.diff(q, axis=0)).max(axis=1)
            for i in np.flatnonzero(steps > resolution + 1e-9)[:10]:
                report.add(f"states {i}-{i + 1}: the {arm} arm jumps {steps[i]:.4f} rad "
                           f"(resolution {resolution})")
    report.checked["states"] = len(result["states"])


def check_tool_and_cable(result, report):
    robot, fk = result["robot"], UrdfReference(result["robot"]["urdf_path"])
    tool = result["tool"]
    tail = np.asarray(tool["tail"])
    anchor = np.asarray(result["task"]["cable"]["anchor"])
    if np.linalg.norm(anchor - np.asarray(result["cable"]["anchor"])) > 1e-12:
        report.add("cable.anchor differs from the task's cable anchor")
    poses = np.array([s["tool_pose"] for s in result["states"]])
    if len(poses) > 1:
        # The tool moves with a hand: between two states no more than a
        # joint step can carry it (3 cm, 0.1 rad is generous for 0.02 rad).
        moves = np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1)
        turns = np.arccos(np.clip((np.einsum("nij,nij->n", poses[:-1, :3, :3], poses[1:, :3, :3]) - 1) / 2, -1, 1))
        for i in np.flatnonzero((moves > 0.03) | (turns > 0.1))[:5]:
            report.add(f"states {i}-{i + 1}: the tool jumps {moves[i]:.3f} m / {turns[i]:.3f} rad")
    previous_free = None
    for i, s in enumerate(result["states"]):
        pose = np.asarray(s["tool_pose"])
        if s["holding_arm"] is not None:
            values = dict(robot["joint_values"])
            for arm in ("right", "left"):
                values.update(zip(robot["joint_names"][arm], s[f"q_{arm}"]))
            tcp = fk.link_pose(robot["tcp_links"][s["holding_arm"]], values)
            grasp = result["grasps"][s["grasp"]]
            expected = tcp @ np.asarray(grasp["tool_in_tcp"])
            err = np.abs(expected - pose).max()
            if err > POSE_TOLERANCE:
                report.add(f"state {i}: tool pose is {err:.2e} away from FK({s['holding_arm']} TCP) * grasp")
            previous_free = None
        else:
            if previous_free is not None and np.abs(previous_free - pose).max() > POSE_TOLERANCE:
                report.add(f"state {i}: the tool moves while no hand holds it")
            previous_free = pose
        cable = np.asarray(s["cable"])
        t_world = pose[:3, :3] @ tail + pose[:3, 3]
        if np.linalg.norm(cable[0] - t_world) > POSE_TOLERANCE:
            report.add(f"state {i}: the cable does not start at the tail point T")
        if np.linalg.norm(cable[-1] - anchor) > POSE_TOLERANCE:
            report.add(f"state {i}: the cable does not end at its anchor {anchor.tolist()}")
        if result["cable"]["mode"] == "fixed" and len(cable) > 2:
            # A fixed-end cable cannot be longer than it is, nor sink into the table.
            length = float(np.linalg.norm(np.diff(cable, axis=0), axis=1).sum())
            if length > result["cable"]["length"] + length_allowance(slack_model(result)) + 1e-6:
                report.add(f"state {i}: the modelled cable is {length:.3f} m, longer than the cable "
                           f"({result['cable']['length']} m)")
            if cable[:, 2].min() < TABLE_TOP - 1e-9:
                report.add(f"state {i}: the modelled cable goes below the table top")
        if s["slider"] is not None and not np.any(np.linalg.norm(cable - np.asarray(s["slider"]), axis=1) < POSE_TOLERANCE):
            report.add(f"state {i}: the cable does not pass through the slider")


def check_collisions(result, report):
    p, client, robot, tool, slider, joints, names, bodies = bullet_world(result)
    allowed = {tuple(sorted(pair)) for pair in result["robot"]["allowed_collisions"]}
    touch = result["robot"]["touch_links"]
    base_values = result["robot"]["joint_values"]
    movers = [b for b, name in bodies.items() if name in ("tool", "slider")]
    others = [b for b in bodies if b != robot]
    pairs = [(robot, robot)] + [(robot, b) for b in others]
    pairs += [(m, b) for i, m in enumerate(movers) for b in others if b != m and (b not in movers or movers.index(b) > i)]
    try:
        for i, s in enumerate(result["states"]):
            values = dict(base_values)
            for arm in ("right", "left"):
                values.update(zip(result["robot"]["joint_names"][arm], s[f"q_{arm}"]))
            for name, value in values.items():
                p.resetJointState(robot, joints[name], value, physicsClientId=client)
            pose = np.asarray(s["tool_pose"])
            p.resetBasePositionAndOrientation(tool, pose[:3, 3].tolist(), quat(pose[:3, :3]), physicsClientId=client)
            if slider is not None:
                sp = s.get("slider_pose")
                sp = np.asarray(sp) if sp is not None else None
                p.resetBasePositionAndOrientation(slider, PARKED if sp is None else sp[:3, 3].tolist(),
                                                  [0, 0, 0, 1] if sp is None else quat(sp[:3, :3]),
                                                  physicsClientId=client)
            # Closest points per body pair: PyBullet's contact pass skips
            # pairs of bodies that are both static, as the tool, the slider
            # and the obstacles are here.
            found = set()
            for body_a, body_b in pairs:
                for c in p.getClosestPoints(body_a, body_b, 0.0, physicsClientId=client):
                    if c[8] > -PENETRATION_TOLERANCE:
                        continue
                    a = names[c[3]] if c[1] == robot else bodies[c[1]]
                    b = names[c[4]] if c[2] == robot else bodies[c[2]]
                    if a == b or (c[1] == c[2] == robot and tuple(sorted((a, b))) in allowed):
                        continue
                    if "slider" in (a, b) and s.get("slider_arm") and \
                            set((a, b)) - {"slider"} <= set(touch.get(s["slider_arm"], [])):
                        continue
                    if "tool" in (a, b) and s["holding_arm"] is not None:
                        hands = [s["holding_arm"]] + ([x for x in ("right", "left") if x != s["holding_arm"]]
                                                      if s.get("both_hands") else [])
                        if set((a, b)) - {"tool"} <= {l for h in hands for l in touch.get(h, [])}:
                            continue
                    found.add(tuple(sorted((a, b))))
            for a, b in sorted(found):
                report.add(f"state {i}: {a} collides with {b} (PyBullet)")
        report.checked["collision_states"] = len(result["states"])
    finally:
        p.disconnect(client)


def check_acc(result, report):
    states = result["states"]
    held = [i for i, s in enumerate(states) if s["grasp"] is not None]
    if not held:
        return
    grasp_ids = {states[i]["grasp"] for i in held}
    if len(grasp_ids) > 1:
        report.checked["acc_segments"] = len(grasp_ids)
    for g in grasp_ids:
        idx = [i for i in held if states[i]["grasp"] == g]
        grasp = result["grasps"][g]
        poses = np.array([states[i]["tool_pose"] for i in idx])
        # The first cable anchor after T: the slider when it is on the cable, else the cable's next point
        # (a rope's anchor F: its next point is 2 cm along it).
        rope = result["cable"]["mode"] == "fixed" and slack_model(result) == "rope"
        anchors = np.array([states[i]["slider"] if states[i].get("slider") is not None else
                            result["cable"]["anchor"] if rope else states[i]["cable"][1] for i in idx])
        bending, phi, acc, acc_ee, acc_tool, sparse = reference_acc(
            poses, anchors, result["tool"]["tail"], result["tool"]["tail_normal"], grasp["u"], grasp["beta"])
        for k in sparse[:5]:
            report.add(f"states {idx[k]}-{idx[k + 1]}: the cable turns pi/2 or more in one step; A_cc is ambiguous")
        for name, ours in (("acc", acc), ("acc_ee", acc_ee), ("acc_tool", acc_tool), ("bending", bending),
                           ("phi_unwrapped", phi)):
            recorded = np.array([states[i][name] for i in idx])
            worst = np.abs(recorded - ours).max()
            if worst > ACC_TOLERANCE:
                k = int(np.argmax(np.abs(recorded - ours)))
                report.add(f"state {idx[k]}: {name} recorded {recorded[k]:.6f}, recomputed {ours[k]:.6f}")
    for i, s in enumerate(states):
        if s["grasp"] is None and s["acc"] != 0.0:
            report.add(f"state {i}: acc {s['acc']} while no hand holds the tool")
    acc_all = np.array([s["acc"] for s in states])
    summary = result["summary"]
    if summary.get("mean_acc_deg") is not None and abs(np.degrees(acc_all.mean()) - summary["mean_acc_deg"]) > 1e-6:
        report.add(f"summary: mean_acc_deg {summary['mean_acc_deg']} but the states give {np.degrees(acc_all.mean())}")
    if summary.get("max_acc_deg") is not None and abs(np.degrees(acc_all.max()) - summary["max_acc_deg"]) > 1e-6:
        report.add(f"summary: max_acc_deg {summary['max_acc_deg']} but the states give {np.degrees(acc_all.max())}")
    held_at_end = bool(states[-1].get("slider_arm"))
    if "slider_held_at_end" in summary and summary["slider_held_at_end"] != held_at_end:
        report.add(f"summary: slider_held_at_end {summary['slider_held_at_end']} but the last state "
                   f"{'holds' if held_at_end else 'does not hold'} the slider")
    report.checked["acc_states"] = len(held)


def check_result(result: dict, collisions: bool = True) -> CheckReport:
    report = CheckReport()
    try:
        validate_result(result)
    except TaskError as exc:
        report.add(f"malformed result file: {exc}")
        return report
    summary = result.get("summary", {})
    states = result.get("states", [])
    if summary.get("success") not in (True, False):
        report.add(f"summary: success is {summary.get('success')!r}, expected true or false")
        return report
    if not summary.get("success"):
        if not summary.get("failure_reason"):
            report.add("summary: success is false but no failure_reason is given")
        if states:
            report.add("summary: a failed plan must not carry states")
        return report
    if not states:
        report.add("summary: success is true but there are no states")
        return report
    if summary.get("failure_reason"):
        report.add("summary: success is true but a failure_reason is given")
    try:
        check_finite(result, report)
        if report.problems:
            return report
        check_bounds(result, report)
        if report.problems:
            return report
        check_task(result, report)
        check_limits_and_continuity(result, report)
        check_tool_and_cable(result, report)
        check_placements(result, report)
        if collisions:
            check_collisions(result, report)
        check_acc(result, report)
    except (KeyError, IndexError, TypeError, ValueError) as exc:
        report.add(f"malformed result file: {type(exc).__name__}: {exc}")
        return report
    for i, s in enumerate(states):
        if s["collisions"]:
            report.add(f"state {i}: the planner itself recorded collisions {s['collisions']}")
    return report
