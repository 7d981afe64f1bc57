"""The work cell of a task: the robot, its collision scene with the task's
obstacles, the tool hanging at its start pose, the slider, the cable and the
tool's grasp database. Planners build one per task."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .grasps import GraspSet, grasp_database
from .robot import Robot
from .scene import Scene
from .tool import RigidObject, Tool, load_object, load_tool

TOOL_OBJECT = "tool"


@dataclass
class WorkCell:
    robot: Robot
    scene: Scene
    tool: Tool
    slider: RigidObject
    grasps: dict[str, GraspSet]   # per arm
    anchor: np.ndarray            # B (balancer) or F (fixed end)
    cable_mode: str
    cable_radius: float
    cable_length: float

    def tail_world(self, tool_pose: np.ndarray) -> np.ndarray:
        return tool_pose[:3, :3] @ self.tool.tail + tool_pose[:3, 3]

    def straight_cable(self, tool_poses: np.ndarray) -> np.ndarray:
        """(N, 2, 3) cables T -> anchor for (N, 4, 4) tool poses."""
        tails = np.einsum("nij,j->ni", tool_poses[:, :3, :3], self.tool.tail) + tool_poses[:, :3, 3]
        return np.stack([tails, np.repeat(self.anchor[None], len(tails), axis=0)], axis=1)


def build_cell(task, robot: Robot | None = None) -> WorkCell:
    robot = robot or Robot.load(task.robot)
    tool = load_tool(task.tool)
    slider = load_object(task.slider)
    scene = Scene(robot)
    task.add_obstacles(scene)
    scene.add_object(TOOL_OBJECT, tool.shapes, task.initial_tool_pose, offsets=tool.offsets)
    scene.set_cable(radius=task.cable.radius)
    grasps = {arm: grasp_database(tool, robot, arm) for arm in robot.arms}
    return WorkCell(robot, scene, tool, slider, grasps, np.asarray(task.cable.anchor, float),
                    task.cable.mode, task.cable.radius, task.cable.length)
