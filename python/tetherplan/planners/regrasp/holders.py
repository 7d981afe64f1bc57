"""Which grasps of the tool-handling arm work where: at the task's poses
(the tool in the hand) and at the table placements (the hand closed on the
resting tool, and its pre-grasp clear of it), each pose's grasps solved in
one IK batch and checked in batched scene calls, the other arm at home."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..cell import TOOL_OBJECT, WorkCell
from ..omms import back_off
from ..sequence import Holder, arms_at, other_arm, tool_held
from ..types import StageClock

GRASPS_TRIED = 200            # an even subsample of the arm's grasp database, at the task's poses
PLACEMENT_GRASPS_TRIED = 60   # a coarser one at the placements, whose regrasp edges are all pairs


@dataclass
class PoseHolders:
    """Keyed by (arm, grasp index into that arm's grasp set)."""
    q: dict[tuple, np.ndarray]      # the arm holding the tool there
    pre: dict[tuple, np.ndarray]    # the pre-grasp behind it (where one was asked for)
    up: dict[tuple, np.ndarray] = field(default_factory=dict)   # the tool held `lift` above (placements)

    def merge(self, other: PoseHolders) -> PoseHolders:
        """These holders and another arm's."""
        return PoseHolders({**self.q, **other.q}, {**self.pre, **other.pre}, {**self.up, **other.up})


def even_subset(n: int, count: int) -> np.ndarray:
    """`count` grasp indices spread evenly over 0..n-1; a smaller subset is
    part of a larger one only by accident, so callers take the coarse one
    from the fine one (`coarser`)."""
    return np.unique(np.linspace(0, n - 1, min(count, n)).astype(int))


def coarser(ids: np.ndarray, count: int) -> np.ndarray:
    if count >= len(ids):
        return ids
    return ids[np.unique(np.linspace(0, len(ids) - 1, count).astype(int))]


def holders_at(cell: WorkCell, task, arm: str, pose: np.ndarray, ids: np.ndarray, clock: StageClock,
               approachable: bool, resting: bool, lift: np.ndarray | None = None) -> PoseHolders:
    """Grasps `ids` that hold the tool at `pose` (IK, the tool in the hand
    clear of everything); with `approachable`, only those whose pre-grasp
    has an IK solution, and, with `resting` (the tool lying there free),
    whose pre-grasp is clear of it; with `lift` (a table placement: (3,)
    in the world), only those that can also hold the tool moved by `lift`,
    where it is lowered from and lifted to (else every sequence through
    the grasp fails on that IK, and banning one step at a time finds the
    next such one)."""
    robot, scene = cell.robot, cell.scene
    frames = pose @ cell.grasps[arm].tcp_in_object[ids]
    home = robot.home(arm)
    with clock.stage("ik"):
        q = robot.ik_batch(arm, frames, seeds=home)
        ok = ~np.isnan(q).any(axis=1)
        pre = np.full_like(q, np.nan)
        if approachable and ok.any():
            distance = task.planner.get("approach_distance")
            pre[ok] = robot.ik_batch(arm, np.array([back_off(f, distance) for f in frames[ok]]), seeds=q[ok])
            ok &= ~np.isnan(pre).any(axis=1)
        up = np.full_like(q, np.nan)
        if lift is not None and ok.any():
            raised = frames[ok].copy()
            raised[:, :3, 3] += np.asarray(lift, float)
            up[ok] = robot.ik_batch(arm, raised, seeds=q[ok])
            ok &= ~np.isnan(up).any(axis=1)
    clock.count("ik_calls", len(ids) * (1 + approachable + (lift is not None)))
    q_other = robot.home(other_arm(robot, arm))
    with clock.stage("grasp_selection"):
        if resting and ok.any():
            # The open hand behind the tool where it lies: one batch.
            with tool_held(cell, None, False, pose):
                clear, _ = scene.check_states(arms_at(robot, arm, pre[ok], np.repeat(q_other[None], ok.sum(), 0)))
            clock.count("collision_checks", int(ok.sum()))
            ok[np.flatnonzero(ok)[~clear]] = False
        for i in np.flatnonzero(ok):
            # Held, the tool moves with the hand and meets the table and the
            # obstacles (a free object is static, and static pairs go unchecked).
            with tool_held(cell, Holder(arm, int(ids[i])), False, task.initial_tool_pose):
                ok[i] = scene.state_valid(arms_at(robot, arm, q[i], q_other))
                if ok[i] and lift is not None:
                    ok[i] = scene.state_valid(arms_at(robot, arm, up[i], q_other))
            clock.count("collision_checks", 1 + (lift is not None))
    scene.move_object(TOOL_OBJECT, task.initial_tool_pose)
    kept = {(arm, int(ids[i])): i for i in np.flatnonzero(ok)}
    return PoseHolders({key: q[i] for key, i in kept.items()},
                       {key: pre[i] for key, i in kept.items()} if approachable else {},
                       {key: up[i] for key, i in kept.items()} if lift is not None else {})
