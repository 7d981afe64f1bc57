"""The cable while the tool rests on the table in O+C with regrasps: as an
obstacle (T -> S -> F, still) for the motions planned meanwhile, and the
placement grasps it rules out before any sequence is searched."""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np

from ...geometry.transforms import segment_pose
from ..cell import SLIDER_OBJECT, TOOL_OBJECT, WorkCell
from ..sequence import arms_at, other_arm, tool_held
from ..types import StageClock
from .planner import RegraspSearch

RESTING_CABLE = "resting_cable"
TAIL_TRIM = 0.03   # m of cable from T the obstacle leaves out (it touches the tool there), as the scene's cable checks


@contextmanager
def cable_obstacle(cell: WorkCell, polyline: np.ndarray, touch=()):
    """The cable while the tool rests (T -> S -> F, still) as capsules in the
    scene, so that motions planned meanwhile keep clear of it; the slider it
    runs through and the fingers holding that may touch it."""
    scene = cell.scene
    points = np.asarray(polyline, float)
    first = points[1] - points[0]
    trim = min(TAIL_TRIM, 0.5 * np.linalg.norm(first))
    points = np.vstack([points[0] + trim * first / np.linalg.norm(first), points[1:]])
    shapes, offsets = [], []
    for a, b in zip(points[:-1], points[1:]):
        if np.linalg.norm(b - a) > 1e-6:
            shapes.append({"kind": "capsule", "dims": [cell.cable_radius, float(np.linalg.norm(b - a)), 0.0]})
            offsets.append(segment_pose(a, b))
    scene.add_object(RESTING_CABLE, shapes, np.eye(4), offsets=offsets)
    allowed = [SLIDER_OBJECT, TOOL_OBJECT] + list(touch)
    for name in allowed:
        scene.allow_collision(RESTING_CABLE, name)
    try:
        yield
    finally:
        for name in allowed:
            scene.disallow_collision(RESTING_CABLE, name)
        scene.remove(RESTING_CABLE)


def prune_for_the_cable(cell: WorkCell, task, search: RegraspSearch, clock: StageClock) -> None:
    """Drop the placement grasps whose hand or pre-grasp would meet the
    cable as it leaves the placed tool (T -> T + alpha_s υ -> F, the
    slider's nominal place): with the slider held there, the hand could
    neither let go nor take the tool again."""
    robot, scene = cell.robot, cell.scene
    v = cell.tool.tail_normal
    for placement, holders in zip(search.placements, search.graph.placements):
        pose = placement.pose
        tail = cell.tail_world(pose)
        cable = cell.cables_through(tail, tail + task.planner["alpha_s"] * (pose[:3, :3] @ v))[0]
        # Either hand's grasps, where the tool may pass between the hands:
        # each checked with the other arm at home.
        for arm in sorted({k[0] for k in holders.q}):
            ks = sorted(k for k in holders.q if k[0] == arm)
            rows = np.array([holders.q[k] for k in ks] + [holders.pre[k] for k in ks])
            home = robot.home(other_arm(robot, arm))
            with cable_obstacle(cell, cable), tool_held(cell, None, False, pose):
                ok, _ = scene.check_states(arms_at(robot, arm, rows, np.repeat(home[None], len(rows), 0)))
            clock.count("collision_checks", len(rows))
            ok = np.asarray(ok).reshape(2, len(ks)).all(axis=0)
            for k, good in zip(ks, ok):
                if not good:
                    del holders.q[k], holders.pre[k]
    scene.move_object(TOOL_OBJECT, task.initial_tool_pose)
