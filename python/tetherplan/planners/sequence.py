"""Motion sequences as segments (one arm moving along a planned path while
the other holds still), the scene set-up each needs (who holds the tool,
which extra gripper may touch it), and their conversion into synchronised
states. Shared by the OMMS and handover planners."""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from ..errors import TaskError
from .cell import PARKED, TAIL_STUB_OBJECT, TOOL_OBJECT, WorkCell
from .measure import grasp_use
from .types import GraspUse, PlanState


@dataclass(frozen=True)
class Holder:
    arm: str
    grasp: int   # index into the arm's grasp set


@dataclass
class Segment:
    phase: str
    arm: str                   # the arm that moves
    path: np.ndarray           # (N, dof) including its first state
    q_other: np.ndarray        # the other arm, still
    holder: Holder | None      # who holds the tool meanwhile
    both_hands: bool = False   # the non-holding gripper may touch the tool
    free_pose: np.ndarray | None = None   # where the unheld tool rests (None: its start pose)
    placement: int | None = None          # ... when that is a table placement (index into the plan's)


def other_arm(robot, arm):
    return next(a for a in robot.arms if a != arm)


def holding_arm(robot, task) -> str:
    """The arm that handles the tool: the task's planner.holding_arm, or the
    robot's first arm."""
    arm = task.planner.get("holding_arm") or robot.arms[0]
    if arm not in robot.arms:
        raise TaskError(f"planner.holding_arm: {arm!r} is not an arm of {robot.name} (its arms: {list(robot.arms)})")
    return arm


def arms_at(robot, arm, q_arm, q_other) -> dict[str, np.ndarray]:
    """{arm name: joints} with `arm` at q_arm and the other arm at q_other
    (single states or (N, dof) rows alike)."""
    return {arm: q_arm, other_arm(robot, arm): q_other}


@contextmanager
def tool_held(cell: WorkCell, holder: Holder | None, both_hands: bool, free_pose: np.ndarray):
    """The scene with the tool in `holder`'s hand (or free at `free_pose`),
    and with the other gripper allowed to touch it when `both_hands`."""
    robot, scene = cell.robot, cell.scene
    allowed = []
    if holder is None:
        scene.move_object(TOOL_OBJECT, free_pose)
    else:
        scene.attach(TOOL_OBJECT, holder.arm, cell.grasps[holder.arm].object_in_tcp[holder.grasp])
        if cell.tail_stub:
            scene.attach(TAIL_STUB_OBJECT, holder.arm,
                         cell.grasps[holder.arm].object_in_tcp[holder.grasp] @ cell.tail_stub_in_tool())
        if both_hands:
            g = robot.gripper(other_arm(robot, holder.arm))
            allowed = list(g.finger_links + g.body_links)
    for link in allowed:
        scene.allow_collision(TOOL_OBJECT, link)
    try:
        yield scene
    finally:
        for link in allowed:
            scene.disallow_collision(TOOL_OBJECT, link)
        if holder is not None:
            scene.detach(TOOL_OBJECT)
            if cell.tail_stub:
                scene.detach(TAIL_STUB_OBJECT)
                scene.move_object(TAIL_STUB_OBJECT, PARKED)
        scene.move_object(TOOL_OBJECT, free_pose)


def segments_to_states(cell: WorkCell, segments: list[Segment], free_pose: np.ndarray):
    """Synchronised states (each segment's first state dropped after the
    first segment: it repeats the previous last state) and the grasps used:
    one per stretch held by one holder, so that a holder that takes the
    tool again (after a handover or a regrasp) starts a stretch of its own,
    its A_cc afresh."""
    robot = cell.robot
    uses: list[GraspUse] = []
    index: dict[Holder, int] = {}
    states = []
    last_holder = None
    for n, seg in enumerate(segments):
        rows = seg.path if n == 0 else seg.path[1:]
        if seg.holder is not None and seg.holder != last_holder:
            index[seg.holder] = len(uses)
            uses.append(grasp_use(cell, seg.holder.arm, seg.holder.grasp))
        last_holder = seg.holder   # a tool let go and taken again is a new stretch
        if seg.holder is not None:
            grasp = cell.grasps[seg.holder.arm].object_in_tcp[seg.holder.grasp]
            if seg.holder.arm == seg.arm:
                tcps = robot.fk_batch(seg.arm, rows)
            else:
                tcps = np.repeat(robot.fk(seg.holder.arm, seg.q_other)[None], len(rows), axis=0)
            tool_poses = tcps @ grasp
        else:
            rest = free_pose if seg.free_pose is None else seg.free_pose
            tool_poses = np.repeat(rest[None], len(rows), axis=0)
        cables = cell.straight_cable(tool_poses) if len(rows) else []
        for q, pose, cable in zip(rows, tool_poses, cables):
            states.append(PlanState(q=arms_at(robot, seg.arm, np.array(q), np.array(seg.q_other)), tool_pose=pose,
                                    holding_arm=None if seg.holder is None else seg.holder.arm,
                                    grasp=None if seg.holder is None else index[seg.holder],
                                    slider=None, cable=cable, phase=seg.phase, both_hands=seg.both_hands,
                                    placement=None if seg.holder is not None else seg.placement))
    return states, uses
