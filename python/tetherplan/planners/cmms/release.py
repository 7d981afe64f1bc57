"""The end of O+C: the cable arm lets the slider go where the path ends
and backs off; the slider clamps the cable, and with a balancer the cable
straightens and carries the slider onto T -> anchor."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ...errors import PlanningError
from ...geometry.transforms import frame_along
from ..cell import SLIDER_OBJECT, TOOL_OBJECT, WorkCell
from ..omms import PRE_GRASP_DISTANCE
from ..sequence import arms_at

# Ways off the released slider, from the approach's own line (tried first)
# to sliding the open jaws off sideways, in their own plane (TCP x): the
# slider slides and turns onto the straightening cable, and the hand must be
# out of its way.
RETREAT_ANGLES = tuple(np.radians([0.0, 45.0, -45.0, 90.0, -90.0]))


@dataclass
class Release:
    q_held: np.ndarray   # the cable arm where the path leaves it, holding the slider
    q_back: np.ndarray   # ... and where it has backed off to
    q_tool: np.ndarray   # the tool arm meanwhile, at the last goal
    # When set, the cable arm first carries the slider onto T -> anchor (the
    # place the straightening cable would take it to), through these (M,
    # dof) states, q_held excluded, and lets go there: nothing slides.
    carry: np.ndarray | None = None


def slider_on_cable(cell: WorkCell, tool_pose: np.ndarray, length: float) -> np.ndarray:
    """The slider `length` from T along the straight cable T -> anchor, its
    hole (z) along the cable."""
    tail = cell.tail_world(tool_pose)
    d = cell.anchor - tail
    d /= np.linalg.norm(d)
    return frame_along(tail + length * d, d)


def released_slider_pose(cell: WorkCell, tool_pose: np.ndarray, held_pose: np.ndarray) -> np.ndarray:
    """Where the released slider ends up: it clamps the cable, and the
    balancer pulls the cable straight, so the slider sits on T -> anchor at
    the cable length it clamped from T, its hole along the cable. With a
    fixed end nothing pulls it: it stays where it was held."""
    if cell.cable_mode == "fixed":
        return held_pose
    return slider_on_cable(cell, tool_pose, np.linalg.norm(held_pose[:3, 3] - cell.tail_world(tool_pose)))


def straightening(cell, final_pose, held_pose) -> list[np.ndarray]:
    """Slider poses after the release, in steps small enough for A_cc to
    follow (5 degrees of cable direction at T at most): with a balancer the
    cable straightens onto T -> B; with a fixed end nothing moves."""
    if cell.cable_mode == "fixed":
        return []
    released = released_slider_pose(cell, final_pose, held_pose)
    tail = cell.tail_world(final_pose)
    held_s, free_s = held_pose[:3, 3], released[:3, 3]
    a, b = held_s - tail, free_s - tail
    turn = np.arccos(np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0, 1.0))
    poses = []
    for t in np.linspace(0.0, 1.0, max(1, int(np.ceil(turn / np.radians(5.0)))) + 1)[1:]:
        pose = released.copy()
        pose[:3, 3] = (1 - t) * held_s + t * free_s
        poses.append(pose)
    return poses


def retreat(tcp, distance, sideways):
    """The TCP moved `distance` away from a grasp: back along its approach
    (TCP -z), turned by `sideways` towards TCP +x. Open jaws slide off the
    object along any direction in that plane; TCP y would push a finger
    into it."""
    step = np.eye(4)
    step[:3, 3] = distance * np.array([np.sin(sideways), 0.0, -np.cos(sideways)])
    return tcp @ step


def _clear_retreat(cell, arm, slider_arm, q_tool, q_from, slider_poses, distance, clock):
    """A backed-off posture of the cable arm (RETREAT_ANGLES x 1, 2, 3
    approach distances) clear of the slider at every one of `slider_poses`,
    or None; the reason when none is."""
    robot, scene = cell.robot, cell.scene
    tcp = robot.fk(slider_arm, q_from)
    reason = "no IK solution to back off from the slider at the end"
    for sideways, factor in itertools.product(RETREAT_ANGLES, (1, 2, 3)):
        q_back = robot.ik(slider_arm, retreat(tcp, factor * distance, sideways), seed=q_from)
        clock.count("ik_calls")
        if q_back is None:
            continue
        clear = True
        for pose in slider_poses:
            scene.move_object(SLIDER_OBJECT, pose)
            clear = clear and scene.state_valid(arms_at(robot, arm, q_tool, q_back))
        clock.count("collision_checks", len(slider_poses))
        if clear:
            return q_back, None
        reason = "the slider sliding along the straightening cable hits the hand that released it"
    return None, reason


def _carry(cell, task, arm, slider_arm, q_tool, q_held, tool_pose, poses, slider_in_tcp, clock) -> np.ndarray:
    """The cable arm from q_held carrying the slider through `poses`, IK
    seeded pose by pose and discretised to the planning resolution, every
    state checked with the slider in the hand and the cable T -> S ->
    anchor; (M, dof), q_held excluded. PlanningError if it cannot."""
    robot, scene = cell.robot, cell.scene
    resolution = task.planner["resolution"]
    tcp_in_slider = np.linalg.inv(slider_in_tcp)
    path, q = [], np.asarray(q_held, float)
    for pose in poses:
        q_next = robot.ik(slider_arm, pose @ tcp_in_slider, seed=q)
        clock.count("ik_calls")
        if q_next is None:
            raise PlanningError("no IK solution to carry the slider onto the straightened cable")
        steps = max(1, int(np.ceil(np.abs(q_next - q).max() / resolution - 1e-9)))
        path += [q + (q_next - q) * (k / steps) for k in range(1, steps + 1)]
        q = q_next
    path = np.array(path)
    sliders = (robot.fk_batch(slider_arm, path) @ slider_in_tcp)[:, :3, 3]
    tails = np.repeat(cell.tail_world(tool_pose)[None], len(path), axis=0)
    gripper = robot.gripper(slider_arm)
    touch = list(gripper.finger_links + gripper.body_links)
    scene.attach(SLIDER_OBJECT, slider_arm, slider_in_tcp, touch)
    scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT] + touch)
    try:
        ok, pairs = scene.check_states(arms_at(robot, arm, np.repeat(q_tool[None], len(path), axis=0), path),
                                       cell.cables_through(tails, sliders))
    finally:
        scene.set_cable(radius=cell.cable_radius)
        scene.detach(SLIDER_OBJECT)
    clock.count("collision_checks", len(path))
    if not ok.all():
        bad = int(np.argmax(~ok))
        raise PlanningError(f"carrying the slider onto the straightened cable collides: {pairs[bad]}")
    return path


def plan_release(cell, task, arm, slider_arm, grasp, synced, slider_in_tcp, clock) -> Release:
    """Open and back off from the slider where the path ends (then home);
    the slider stays clamped on the cable. With a balancer the cable then
    straightens and the slider slides with it: the hand backs off far
    enough (1, 2 or 3 approach distances) to stay clear of it, along its
    approach or turned 45 or 90 degrees sideways (RETREAT_ANGLES); where
    every such retreat meets the sliding slider, the hand first carries the
    slider to where the cable would take it and lets go there."""
    robot, scene = cell.robot, cell.scene
    q_last = synced.q[slider_arm][-1]
    q_tool = synced.q[arm][-1]
    final_pose = robot.fk(arm, q_tool) @ grasp.tool_in_tcp
    held_pose = robot.fk(slider_arm, q_last) @ slider_in_tcp
    sliding = straightening(cell, final_pose, held_pose)
    distance = task.planner.get("approach_distance", PRE_GRASP_DISTANCE)
    scene.attach(TOOL_OBJECT, arm, grasp.tool_in_tcp)
    try:
        q_back, reason = _clear_retreat(cell, arm, slider_arm, q_tool, q_last, sliding, distance, clock)
        if q_back is not None:
            return Release(q_last, q_back, q_tool)
        if sliding:
            try:
                carry = _carry(cell, task, arm, slider_arm, q_tool, q_last, final_pose, sliding, slider_in_tcp,
                               clock)
            except PlanningError as exc:
                reason += f"; carrying it there first: {exc}"
            else:
                q_back, why = _clear_retreat(cell, arm, slider_arm, q_tool, carry[-1], sliding[-1:], distance,
                                             clock)
                if q_back is not None:
                    return Release(q_last, q_back, q_tool, carry)
                reason += f"; carried there first: {why}"
    finally:
        scene.detach(TOOL_OBJECT)
        scene.move_object(TOOL_OBJECT, task.initial_tool_pose)
    raise PlanningError(reason)
