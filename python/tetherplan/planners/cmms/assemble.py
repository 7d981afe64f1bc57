"""An O+C plan's states from its planned pieces (CmmsMotion): the cable
arm's approach to the resting slider, the tool pick with the slider held
at rest, both arms together through the goals, and the release (when
there is one)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cell import WorkCell
from ..sequence import Segment, arms_at
from ..types import GraspUse, PlanState
from .connect import SyncedPath
from .release import Release, released_slider_pose, straightening


@dataclass
class CmmsMotion:
    """Everything an O+C plan is made of, before it becomes states."""
    tool_arm: str
    slider_arm: str
    grasp: GraspUse                 # the tool grasp
    slider_rest: np.ndarray         # 4x4, the slider resting on the cable
    slider_in_tcp: np.ndarray       # 4x4, the slider in the cable arm's TCP frame while held
    slider_approach: list[np.ndarray]  # cable-arm paths home -> pre-grasp -> grasp of the resting slider
    q_slider_grasp: np.ndarray      # the cable arm holding the slider at rest
    tool_pick: list[Segment]        # the tool arm's pick, the slider held at rest
    synced: SyncedPath              # both arms through the goals
    release: Release | None         # None: the cable arm still holds the slider at the end


def states_for_arm_path(cell, arm, path, q_other, tool_pose, phase, slider=None, slider_pose=None,
                         slider_arm=None, holder=None, grasp_id=None):
    """States of one arm moving with everything else still; `slider` is S
    while held (the cable then runs T -> S -> anchor), `slider_pose` the
    slider's pose, held or resting on the cable."""
    robot = cell.robot
    states = []
    for q in path:
        if slider is not None:
            cable = cell.cables_through(cell.tail_world(tool_pose), slider)[0]
        elif cell.cable_mode == "fixed" and slider_pose is not None:
            # Nothing pulls a fixed-end cable straight: it runs through the
            # resting slider, then hangs to F.
            cable = cell.cables_through(cell.tail_world(tool_pose), slider_pose[:3, 3])[0]
        else:
            cable = cell.straight_cable(tool_pose[None])[0]
        states.append(PlanState(arms_at(robot, arm, np.array(q), np.array(q_other)), tool_pose, holder, grasp_id,
                                slider, cable, phase,
                                slider_pose=slider_pose, slider_arm=slider_arm))
    return states


def pick_states(cell: WorkCell, task, m: CmmsMotion) -> list[PlanState]:
    """The cable arm takes the resting slider, then the tool arm picks the
    tool with the slider held at rest."""
    robot = cell.robot
    start, rest = task.initial_tool_pose, m.slider_rest
    home_arm = robot.home(m.tool_arm)
    to_pre, in_ = m.slider_approach
    states = states_for_arm_path(cell, m.slider_arm, to_pre, home_arm, start, "approach", slider_pose=rest)
    # The approach's last configuration is the grasp itself, the next state,
    # where the hand holds the slider with the cable running through it.
    states += states_for_arm_path(cell, m.slider_arm, in_[1:-1], home_arm, start, "approach", slider_pose=rest)
    rest_s = rest[:3, 3]
    states += states_for_arm_path(cell, m.slider_arm, [m.q_slider_grasp], home_arm, start, "grasp", rest_s, rest,
                                  m.slider_arm)
    for seg in m.tool_pick:
        rows = seg.path[1:]
        holder = seg.holder is not None
        tool_poses = robot.fk_batch(m.tool_arm, rows) @ m.grasp.tool_in_tcp if holder else [start] * len(rows)
        for q, pose in zip(rows, tool_poses):
            states.append(PlanState(arms_at(robot, m.tool_arm, np.array(q), np.array(m.q_slider_grasp)), pose,
                                    m.tool_arm if holder else None, 0 if holder else None,
                                    rest_s, cell.cables_through(cell.tail_world(pose), rest_s)[0], seg.phase,
                                    slider_pose=rest, slider_arm=m.slider_arm))
    return states


def synced_states(cell: WorkCell, m: CmmsMotion) -> list[PlanState]:
    robot, synced = cell.robot, m.synced
    tool_poses = robot.fk_batch(m.tool_arm, synced.q[m.tool_arm]) @ m.grasp.tool_in_tcp
    slider_poses = robot.fk_batch(m.slider_arm, synced.q[m.slider_arm]) @ m.slider_in_tcp
    return [PlanState({a: synced.q[a][i].copy() for a in robot.arms}, tool_poses[i], m.tool_arm, 0,
                      slider_poses[i][:3, 3], synced.cables[i], "transfer",
                      slider_pose=slider_poses[i], slider_arm=m.slider_arm)
            for i in range(len(synced.source))]


def release_states(cell: WorkCell, m: CmmsMotion, final_pose) -> list[PlanState]:
    """With a fixed end, the hand may first carry the slider to where its
    cable lies clear; it opens and backs off, the slider staying where it
    was held; then the cable straightens (the slider clamps it and slides
    onto T -> anchor), and the hand goes home (both motions planned by the
    release, around the cable)."""
    r = m.release
    held_pose = r.held_pose
    released = released_slider_pose(cell, final_pose, held_pose)
    held = dict(holder=m.tool_arm, grasp_id=0)
    robot = cell.robot
    states = []
    for q, pose in zip(r.carry, robot.fk_batch(m.slider_arm, r.carry) @ m.slider_in_tcp if len(r.carry) else []):
        states += states_for_arm_path(cell, m.slider_arm, [q], r.q_tool, final_pose, "release", slider=pose[:3, 3],
                                      slider_pose=pose, slider_arm=m.slider_arm, **held)
    states += states_for_arm_path(cell, m.slider_arm, r.back[1:], r.q_tool, final_pose, "release",
                                 slider=held_pose[:3, 3], slider_pose=held_pose, **held)
    for pose in straightening(cell, final_pose, held_pose):
        states += states_for_arm_path(cell, m.slider_arm, [r.q_back], r.q_tool, final_pose, "release",
                                      slider=pose[:3, 3], slider_pose=pose, **held)
    states += states_for_arm_path(cell, m.slider_arm, r.home[1:], r.q_tool, final_pose, "release",
                                  slider_pose=released, **held)
    return states


def assemble(cell: WorkCell, task, motion: CmmsMotion) -> list[PlanState]:
    """The plan's synchronised states, in order."""
    synced = synced_states(cell, motion)
    released = [] if motion.release is None else release_states(cell, motion, synced[-1].tool_pose)
    return pick_states(cell, task, motion) + synced + released
