"""A task mirrored through the robot's sagittal plane, for the other arm."""

from __future__ import annotations

import numpy as np

from .task import Task, task_from_dict

# The work cell's mirror plane is the robot's sagittal plane y = 0.
_MIRROR = np.diag([1.0, -1.0, 1.0])


def _mirrored_pose(d: dict) -> dict:
    """A pose dict reflected through y = 0: the position's y negated, the
    rotation R -> M R M (a rotation again), i.e. quaternion (-x, y, -z, w)."""
    x, y, z, w = d["quaternion"]
    p = d["position"]
    return {**d, "position": [p[0], -p[1], p[2]], "quaternion": [-x, y, -z, w]}


def mirrored_task(task: Task, holding_arm: str | None = None) -> Task:
    """The task reflected through the robot's sagittal plane (y -> -y):
    goals, start pose, obstacles and the cable anchor; with `holding_arm`,
    that arm takes the tool. A tool symmetric about its own axis (as the
    default one is) makes the mirrored task as feasible for the other arm
    as the original is for its own."""
    d = task.to_dict()
    d.pop("source", None)
    d["name"] = f"{task.name}_mirrored"
    d["initial_tool_pose"] = _mirrored_pose(d["initial_tool_pose"])
    d["goals"] = [_mirrored_pose(g) for g in d["goals"]]
    d["cable"]["anchor"] = (_MIRROR @ np.asarray(d["cable"]["anchor"], float)).tolist()
    d["obstacles"] = [dict(o, center=[o["center"][0], -o["center"][1], o["center"][2]],
                           **({"yaw": -o["yaw"]} if "yaw" in o else {})) for o in d["obstacles"]]
    if holding_arm is not None:
        d["planner"]["holding_arm"] = holding_arm
    return task_from_dict(d, name=d["name"])
