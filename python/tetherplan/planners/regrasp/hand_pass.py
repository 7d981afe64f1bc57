"""O+C passing the tool from one hand to the other at a table placement,
the slider changing hands the other way.

The tool hand lets go of the resting tool and goes home while the cable
hand still holds the slider (the cable stays clear of the placed tool).
The cable hand moves the slider to a hold it can back off from without
meeting the cable; the first hand comes and takes the slider out of it;
the cable hand backs off and takes the tool. The roles have swapped: the
next stretch's CMMS moves the slider with the first hand. Every state is checked
with its cable T -> S -> F against the robot, the obstacles and the placed
tool (RegraspCmms._free_states)."""

from __future__ import annotations

import numpy as np

from ...errors import PlanningError
from ..cell import PARKED, SLIDER_OBJECT, TOOL_OBJECT
from ..cmms.release import RETREAT_ANGLES, retreat
from ..omms import plan_motion
from ..seeds import derive_seed
from ..sequence import arms_at, other_arm, tool_held
from .resting_cable import cable_obstacle
from .slider_holds import retake_grasps

SLIDE_ALONG = (0.0, 0.06, 0.12, -0.04)   # m along the cable's stretch from T where the slider may be handed over
HAND_OVER_HOLDS = 3                       # of the holds the hand can back off from, nearest first
BACK_OFF_SAMPLES = (0.0, 0.05, 0.15, 0.4, 1.0)   # fractions of the back-off (joint line) checked against the cable


def pass_between_hands(planner, key, q_slider, slider_in_tcp, seed, ahead=None):
    """The pass for regrasp step `key` (its grasps k and k2 of different
    arms) with the cable arm holding the slider at q_slider. Returns
    (states, the new cable arm's joints holding the slider, its slider
    grasp, the slider in its TCP); `planner.arm` and `planner.slider_arm`
    are swapped. `ahead`: the next stretch's held states and tool grasp
    (the new cable hand's grasp of the slider is chosen for them).
    PlanningError names the motion that failed."""
    robot, clock, search = planner.cell.robot, planner.clock, planner.search
    _, _, p, k, k2 = key
    first, second = k[0], k2[0]
    if (first, second) != (planner.arm, planner.slider_arm):
        raise PlanningError(f"the tool is in the {planner.arm} hand, not the {first}")
    holders, pose = search.graph.placements[p], search.placements[p].pose
    index = search.used.setdefault(p, len(search.used))
    home_first = robot.home(first)

    # The tool hand backs off and goes home round the held slider.
    back = _arm_motion(planner, first, holders.q[k], holders.pre[k], second, q_slider, slider_in_tcp, pose,
                       derive_seed(seed, 0), f"letting go of the tool at placement {p}")
    away = _arm_motion(planner, first, holders.pre[k], home_first, second, q_slider, slider_in_tcp, pose,
                       derive_seed(seed, 1), f"the {first} arm going home from placement {p}")
    states = planner._free_states(first, back, q_slider, pose, index, slider_in_tcp)
    states += planner._free_states(first, away, q_slider, pose, index, slider_in_tcp)

    # The first hand takes the slider out of the cable hand, which then takes
    # the tool. Where the cable hand holds it now, its palm may sit in the
    # cable (a held slider's hand may touch it): it first moves the slider
    # to a hold it can back off from.
    failures = []
    for n, q_hold in enumerate(hand_over_holds(planner, pose, q_slider, slider_in_tcp, home_first)[:HAND_OVER_HOLDS]):
        try:
            rest = _hand_over_the_slider(planner, key, q_slider, q_hold, slider_in_tcp, derive_seed(seed, 10 + n), ahead)
        except PlanningError as exc:
            failures.append(str(exc))
            continue
        clock.count("hand_passes")
        return (states + rest[0],) + rest[1:]
    raise PlanningError("no hold of the slider to hand it over from"
                        + (f" ({'; '.join(failures[:2])})" if failures else ""))


def hand_over_holds(planner, pose, q_slider, slider_in_tcp, q_tool) -> np.ndarray:
    """Cable-arm joints holding the slider turned about the cable and slid
    along its straight stretch from T (SLIDE_ALONG), from which the open
    hand can back off (a way of RETREAT_ANGLES) without meeting the cable
    T -> S -> F, the tool resting at `pose` and the tool arm at q_tool; in
    one batch. Nearest to q_slider first."""
    cell, robot, scene, task = planner.cell, planner.cell.robot, planner.cell.scene, planner.task
    arm = planner.slider_arm
    tail = cell.tail_world(pose)
    targets, q = planner.moved_holds(q_slider, slider_in_tcp, tail, SLIDE_ALONG)
    found = np.flatnonzero(~np.isnan(q).any(axis=1))
    if not len(found):
        return np.empty((0, len(q_slider)))
    backs = np.array([retreat(targets[i], task.planner["approach_distance"], a) for i in found
                      for a in RETREAT_ANGLES])
    q_backs = robot.ik_batch(arm, backs, seeds=np.repeat(q[found], len(RETREAT_ANGLES), 0))
    planner.clock.count("ik_calls", len(backs))
    holds = np.repeat(q[found], len(RETREAT_ANGLES), 0)
    rows = np.concatenate([holds + f * (q_backs - holds) for f in BACK_OFF_SAMPLES])
    sliders = np.tile((robot.fk_batch(arm, holds) @ slider_in_tcp)[:, :3, 3], (len(BACK_OFF_SAMPLES), 1))
    reached = np.tile(~np.isnan(q_backs).any(axis=1), len(BACK_OFF_SAMPLES))
    rows[~reached] = holds[np.flatnonzero(~reached) % len(holds)]
    cables = cell.cables_through(np.repeat(tail[None], len(rows), 0), sliders)
    scene.move_object(SLIDER_OBJECT, PARKED)
    scene.move_object(TOOL_OBJECT, pose)
    scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT])
    try:
        ok, _ = scene.check_states(arms_at(robot, arm, rows, np.repeat(np.asarray(q_tool)[None], len(rows), 0)), cables)
    finally:
        scene.set_cable(radius=cell.cable_radius)
        scene.move_object(TOOL_OBJECT, task.initial_tool_pose)
    planner.clock.count("collision_checks", len(rows))
    ok = (np.asarray(ok) & reached & cell.cables_reach(cables[:, 0], cables[:, 1]))
    ok = ok.reshape(len(BACK_OFF_SAMPLES), len(found), len(RETREAT_ANGLES)).all(axis=0).any(axis=1)
    good = q[found[ok]]
    return good[np.argsort(np.abs(good - q_slider).sum(axis=1), kind="stable")]


def _arm_motion(planner, moving, q_from, q_to, holder, q_holder, slider_in_tcp, pose, seed, stage):
    """`moving` from q_from to q_to while `holder` holds the slider still at
    q_holder (slider_in_tcp) and the tool rests at `pose`, round the cable
    T -> S -> F; PlanningError naming `stage`."""
    cell, robot = planner.cell, planner.cell.robot
    scene = cell.scene
    touch = planner._touch(holder)
    held = robot.fk(holder, q_holder) @ slider_in_tcp
    cable = cell.cables_through(cell.tail_world(pose), held[:3, 3])[0]
    scene.attach(SLIDER_OBJECT, holder, slider_in_tcp, touch)
    try:
        with cable_obstacle(cell, cable, touch), tool_held(cell, None, False, pose):
            return plan_motion(cell, moving, q_from, q_to, q_holder, seed, planner.task, planner.clock, stage=stage)
    finally:
        scene.detach(SLIDER_OBJECT, arms_at(robot, holder, q_holder, q_from))


def _back_off(planner, arm, q_hold, holder, q_holder, slider_in_tcp, pose, seed, stage):
    """(joints backed off, path): `arm`'s open hand backing off the slider
    that `holder` now holds, along the approach or turned sideways
    (RETREAT_ANGLES), the first way that plans."""
    robot, task = planner.cell.robot, planner.task
    tcp = robot.fk(arm, q_hold)
    failure = "no IK solution"
    for n, sideways in enumerate(RETREAT_ANGLES):
        q_back = robot.ik(arm, retreat(tcp, task.planner["approach_distance"], sideways), seed=q_hold)
        planner.clock.count("ik_calls")
        if q_back is None:
            continue
        try:
            return q_back, _arm_motion(planner, arm, q_hold, q_back, holder, q_holder, slider_in_tcp, pose,
                                       derive_seed(seed, n), stage)
        except PlanningError as exc:
            failure = str(exc)
    raise PlanningError(f"no way to back off from the slider ({failure})")


def _held_by(planner, arm):
    """Make `arm` the one holding the slider, the other the tool."""
    planner.arm, planner.slider_arm = other_arm(planner.cell.robot, arm), arm


def _hand_over_the_slider(planner, key, q_slider, q_hold, slider_in_tcp, seed, ahead):
    """The cable hand moves the slider to q_hold; the first hand comes from
    home and takes it there, out of that hand; the cable hand backs off and
    takes the tool. The slider is never let go: let go in the air over the
    placed tool, the slack cable falls onto it (in the replay, even a
    weightless slider's cable moved the standing screwdriver 5 mm).
    Returns (states, joints, slider grasp, slider in TCP) as
    pass_between_hands."""
    robot, task, search = planner.cell.robot, planner.task, planner.search
    _, _, p, k, k2 = key
    first, second = k[0], k2[0]
    holders, pose = search.graph.placements[p], search.placements[p].pose
    index = search.used[p]
    home_first = robot.home(first)
    states = []
    if not np.allclose(q_hold, q_slider):
        move = planner._cable_arm_motion(q_slider, q_hold, home_first, pose, None, slider_in_tcp,
                                         derive_seed(seed, 0))
        states += planner._free_states(second, move, home_first, pose, index, slider_in_tcp)
    held = robot.fk(second, q_hold) @ slider_in_tcp
    # The first hand's grasps of the slider where the cable hand holds it,
    # clear of that hand (those that hold the slider where the next stretch
    # ends first).
    _held_by(planner, first)
    takes = retake_grasps(planner, held, q_hold, pose, ahead)
    _held_by(planner, second)
    failures = []
    for n, (g, q_take) in enumerate(takes):
        tcp = robot.fk(first, q_take)
        q_pre = robot.ik(first, retreat(tcp, task.planner["approach_distance"], 0.0), seed=q_take)
        planner.clock.count("ik_calls")
        if q_pre is None:
            continue
        first_in_tcp = np.linalg.inv(tcp) @ held
        try:
            steps = derive_seed(seed, 10 + n)
            to = _arm_motion(planner, first, home_first, q_pre, second, q_hold, slider_in_tcp, pose,
                             derive_seed(steps, 0), f"the {first} arm coming to take the slider at placement {p}")
            into = _arm_motion(planner, first, q_pre, q_take, second, q_hold, slider_in_tcp, pose,
                               derive_seed(steps, 1), f"the {first} hand taking the slider at placement {p}")
            taken = planner._free_states(first, to, q_hold, pose, index, slider_in_tcp)
            taken += planner._free_states(first, into, q_hold, pose, index, slider_in_tcp)
            # The first hand has closed on the slider where it arrives: from
            # there on it holds it, and the cable hand lets go.
            taken[-1].slider_arm = first
            _held_by(planner, first)
            q_back, back = _back_off(planner, second, q_hold, first, q_take, first_in_tcp, pose, derive_seed(steps, 2),
                                     f"the {second} hand letting go of the slider at placement {p}")
            over = _arm_motion(planner, second, q_back, holders.pre[k2], first, q_take, first_in_tcp, pose,
                               derive_seed(steps, 3), f"the {second} arm coming to placement {p}")
            grip = _arm_motion(planner, second, holders.pre[k2], holders.q[k2], first, q_take, first_in_tcp, pose,
                               derive_seed(steps, 4), f"taking the tool at placement {p} in grasp {k2}")
            for path in (back, over, grip):
                taken += planner._free_states(second, path, q_take, pose, index, first_in_tcp)
        except PlanningError as exc:
            _held_by(planner, second)
            failures.append(f"slider grasp {g}: {exc}")
            continue
        # The roles have swapped: the next stretch starts with the first
        # hand holding the slider here and the cable hand closing on the tool.
        return states + taken, q_take, g, first_in_tcp
    raise PlanningError("the first hand cannot take the slider from the cable hand"
                        + (f" ({'; '.join(failures[:2])})" if failures else ": no grasp of it is clear"))
