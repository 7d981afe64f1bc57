"""Grasps of a tethered tool that leave its cable's exit free. The cable
runs straight out of the tail for the tool's `cable_exit` (its strain
relief) before it can bend; a grasp whose fingers or palm lie on that
stretch would pinch the cable or kink it against the hand. Those grasps are
left out of the work cell for every planner: the angle accumulation cannot
judge them either, since their grasp angle β is already near zero with the
cable straight behind the tail."""

from __future__ import annotations

import numpy as np

from .. import _core
from ..geometry.transforms import frame_along
from ..model.robot import Robot
from ..world.objects import Tool
from .database import GraspParameters, GraspSet, gripper_geometry


def pinches_cable_exit(grasps: GraspSet, tool: Tool, robot: Robot, arm: str, cable_radius: float,
                       clearance: float = GraspParameters.clearance) -> np.ndarray:
    """(N,) True where the gripper, opened as for the grasp (width plus
    `clearance` per finger, as the database checks it), meets the capsule
    of the cable's exit: from T along υ for `tool.cable_exit`, the cable's
    radius thick."""
    out = np.zeros(len(grasps), dtype=bool)
    if tool.cable_exit <= 0 or len(grasps) == 0:
        return out
    exit_shape = [{"kind": "capsule", "dims": [float(cable_radius), float(tool.cable_exit), 0.0]}]
    exit_pose = [frame_along(tool.tail + 0.5 * tool.cable_exit * tool.tail_normal, tool.tail_normal)]
    openings = np.round(grasps.widths / 2 + clearance, 4)
    for opening in np.unique(openings):
        mask = openings == opening
        shapes, offsets = gripper_geometry(robot, arm, float(opening))
        out[mask] = _core.groups_collide(shapes, offsets, exit_shape, exit_pose, grasps.tcp_in_object[mask])
    return out


def clear_of_cable_exit(grasps: GraspSet, tool: Tool, robot: Robot, arm: str, cable_radius: float) -> GraspSet:
    """The grasps that leave the cable's exit free, in their order."""
    keep = ~pinches_cable_exit(grasps, tool, robot, arm, cable_radius)
    return GraspSet(grasps.object_name, grasps.arm, grasps.tcp_in_object[keep], grasps.widths[keep])
