"""Where a fixed-end slider is let go. Nothing pulls a fixed-end cable
straight, so the released slider clamps the cable where the hand leaves
it, and the cable lies T -> S -> F from there on. When that shape at the
path's end touches the robot, or the hand finds no way off the slider
there, the cable arm first carries the slider (the
tool arm holding still at the last goal) to a clamp position whose cable
lies clear: positions around the held one (the cable from T turned a
little, lengthened or shortened, raised), each reached by a straight
joint motion that keeps the cable clear, long enough and A_cc within the
threshold."""

from __future__ import annotations

import itertools

import numpy as np

from ...cable import acc as acc_metric
from ...errors import PlanningError
from ..cell import SLIDER_OBJECT, TOOL_OBJECT
from ..sequence import arms_at
from .laid_cable import RELEASE_MARGIN, robot_links_touched

CLAMP_STRETCH = (1.0, 1.3, 0.75)             # x the held distance from T
CLAMP_TURNS = tuple(np.radians([0.0, 20.0, 40.0]))   # the cable from T turned by, about 4 axes
CLAMP_LIFTS = (0.0, 0.05, 0.10)              # m raised
GUIDED_SLIDE = 0.04   # m a balancer's slider may be left to slide onto T -> B by itself


def clamp_positions(tail: np.ndarray, held: np.ndarray) -> list[np.ndarray]:
    """Slider centres to try around the held one (it excluded): the line
    T -> S stretched, turned about four axes across it, raised; the least
    changed first (unraised before raised, unturned before turned)."""
    d = held - tail
    r = np.linalg.norm(d)
    u = d / r
    a = np.cross(u, [0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.cross(u, [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(u, a)
    out = []
    for lift, turn, stretch in itertools.product(CLAMP_LIFTS, CLAMP_TURNS, CLAMP_STRETCH):
        for axis in ((a, b, -a, -b) if turn else (a,)):
            w = np.cos(turn) * u + np.sin(turn) * axis
            p = tail + stretch * r * w + [0.0, 0.0, lift]
            if np.linalg.norm(p - held) > 1e-6:
                out.append(p)
    return out


def guided_positions(held: np.ndarray, released: np.ndarray) -> list[np.ndarray]:
    """With a balancer: slider centres on the way from the held one to
    where the straightened cable takes it (`released`, on T -> B), each
    leaving at most GUIDED_SLIDE of that way, the nearest to T -> B first.
    A slider let go far from T -> B is yanked there by the balancer, cable
    and all; guided most of the way by the hand, it slides the rest gently."""
    way = released - held
    length = np.linalg.norm(way)
    if length <= GUIDED_SLIDE:
        return []
    return [released - f * GUIDED_SLIDE * way / length for f in (0.5, 1.0)] + \
        [held + f * way for f in (0.75, 0.5) if (1 - f) * length > GUIDED_SLIDE]


def _carry_states(q_from, q_to, resolution):
    steps = max(1, int(np.ceil(np.abs(q_to - q_from).max() / resolution - 1e-9)))
    return np.linspace(q_from, q_to, steps + 1)[1:]


def _carry_problem(cell, arm, slider_arm, q_tool, rows, sliders, tail):
    """Why a carry of the held slider (the tool arm still) is refused, or None."""
    scene = cell.scene
    cables = cell.cables_through(np.repeat(tail[None], len(rows), axis=0), sliders)
    if not cell.cables_reach(cables[:, 0], cables[:, 1]).all():
        return "the cable does not reach its fixed end"
    ok, pairs = scene.check_states(arms_at(cell.robot, slider_arm, rows, np.repeat(q_tool[None], len(rows), axis=0)),
                                   cables)
    bad = np.flatnonzero(~np.asarray(ok))
    return None if not len(bad) else "-".join(pairs[bad[0]][0]) if pairs[bad[0]] else "invalid"


def clear_clamps(cell, task, arm, slider_arm, grasp, synced, slider_in_tcp, clock, positions=None):
    """Each (the cable arm's carry path, start excluded, and the slider's
    pose at its end) to a clamp position whose released cable is clear of
    the robot, in the order of `positions` (clamp_positions around the
    held one by default); PlanningError, naming what was wrong with each
    position, once none is left. The scene is as it was whenever one is
    handed out."""
    robot, scene = cell.robot, cell.scene
    q_last, q_tool = synced.q[slider_arm][-1], synced.q[arm][-1]
    final_pose = robot.fk(arm, q_tool) @ grasp.tool_in_tcp
    held_tcp = robot.fk(slider_arm, q_last)
    tail = cell.tail_world(final_pose)
    threshold = np.radians(task.planner["threshold_deg"])
    tool_poses = robot.fk_batch(arm, synced.q[arm]) @ grasp.tool_in_tcp
    gripper = robot.gripper(slider_arm)
    touch = list(gripper.finger_links + gripper.body_links)
    reasons = {}
    if positions is None:
        positions = clamp_positions(tail, (held_tcp @ slider_in_tcp)[:3, 3])
    for p in positions:
        clock.require("choosing where to let the slider go")
        scene.attach(TOOL_OBJECT, arm, grasp.tool_in_tcp)
        scene.attach(SLIDER_OBJECT, slider_arm, slider_in_tcp, touch)
        try:
            scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT] + touch)
            # The hand keeps its orientation and moves the slider's centre to p.
            target = held_tcp.copy()
            target[:3, 3] += p - (held_tcp @ slider_in_tcp)[:3, 3]
            q = robot.ik(slider_arm, target, seed=q_last)
            clock.count("ik_calls")
            if q is None:
                reasons.setdefault("no IK solution", 0)
                reasons["no IK solution"] += 1
                continue
            rows = _carry_states(q_last, q, task.planner["resolution"])
            sliders = (robot.fk_batch(slider_arm, rows) @ slider_in_tcp)[:, :3, 3]
            problem = _carry_problem(cell, arm, slider_arm, q_tool, rows, sliders, tail)
            clock.count("collision_checks", len(rows))
            if problem is None:
                acc = acc_metric.angle_accumulation(
                    np.concatenate([tool_poses, np.repeat(final_pose[None], len(rows), axis=0)]),
                    np.concatenate([synced.slider, sliders]), cell.tool.tail, cell.tool.tail_normal,
                    grasp.u, grasp.beta).acc
                problem = None if acc.max() <= threshold else "A_cc over the threshold"
            if problem is None:
                scene.set_cable(radius=cell.cable_radius)
                links = robot_links_touched(cell, arms_at(robot, arm, q_tool, robot.home(slider_arm)),
                                            cell.cables_through(tail, p)[0], margin=RELEASE_MARGIN)
                problem = f"its cable lies on {', '.join(links)}" if links else None
            if problem is not None:
                reasons[problem] = reasons.get(problem, 0) + 1
        finally:
            scene.set_cable(radius=cell.cable_radius)
            scene.detach(SLIDER_OBJECT, arms_at(robot, slider_arm, q_last, q_tool))
            scene.detach(TOOL_OBJECT)
            scene.move_object(TOOL_OBJECT, task.initial_tool_pose)
        if problem is None:
            yield rows, robot.fk(slider_arm, rows[-1]) @ slider_in_tcp
            reasons["no way off the slider there"] = reasons.get("no way off the slider there", 0) + 1
    raise PlanningError("no clamp position for the cable leaves it clear of the robot ("
                        + ", ".join(f"{n} x {k}" for k, n in reasons.items()) + ")")
