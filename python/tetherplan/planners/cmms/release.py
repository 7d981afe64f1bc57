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
    q_held: np.ndarray   # the cable arm where it lets the slider go
    q_back: np.ndarray   # ... and where it has backed off to
    q_tool: np.ndarray   # the tool arm meanwhile, at the last goal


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


def plan_release(cell, task, arm, slider_arm, grasp, synced, slider_in_tcp, clock) -> Release:
    """Open and back off from the slider where the path ends (then home);
    the slider stays clamped on the cable. With a balancer the cable then
    straightens and the slider slides with it: the hand backs off far
    enough (1, 2 or 3 approach distances) to stay clear of it, along its
    approach or, where that line meets the sliding slider, turned 45 or 90
    degrees sideways (RETREAT_ANGLES)."""
    robot, scene = cell.robot, cell.scene
    q_last = synced.q[slider_arm][-1]
    q_tool = synced.q[arm][-1]
    final_pose = robot.fk(arm, q_tool) @ grasp.tool_in_tcp
    held_pose = robot.fk(slider_arm, q_last) @ slider_in_tcp
    sliding = straightening(cell, final_pose, held_pose)
    distance = task.planner.get("approach_distance", PRE_GRASP_DISTANCE)
    reason = "no IK solution to back off from the slider at the end"
    scene.attach(TOOL_OBJECT, arm, grasp.tool_in_tcp)
    held_tcp = robot.fk(slider_arm, q_last)
    try:
        for sideways, factor in itertools.product(RETREAT_ANGLES, (1, 2, 3)):
            q_back = robot.ik(slider_arm, retreat(held_tcp, factor * distance, sideways), seed=q_last)
            clock.count("ik_calls")
            if q_back is None:
                continue
            clear = True
            for pose in sliding:
                scene.move_object(SLIDER_OBJECT, pose)
                clear = clear and scene.state_valid(arms_at(robot, arm, q_tool, q_back))
            clock.count("collision_checks", len(sliding))
            if clear:
                return Release(q_last, q_back, q_tool)
            reason = "the slider sliding along the straightening cable hits the hand that released it"
    finally:
        scene.detach(TOOL_OBJECT)
        scene.move_object(TOOL_OBJECT, task.initial_tool_pose)
    raise PlanningError(reason)
