"""Whether the cable arm can hold the slider at the last goal, judged per
tool grasp before its OMMS is planned. The CMMS's motion must end with the
slider held there (connect.py), whether the plan then lets it go or keeps
it: a tool grasp whose last configuration leaves the cable arm no slider
placement costs its whole OMMS, the slider-grasp ranking and a candidate
run over the path before that is found out, twice (two alpha_s).

Where the configuration the grasp selection found does not allow it,
other IK branches of the same last goal pose are tried: the tool arm's
elbow decides how much room the cable arm has behind the tail.

Before any of that, once per task: whether the cable arm could hold the
slider there at all, with the tool standing free at the last goal and the
tool arm at home. Where it cannot (a tail pointing into the table or at
the robot's chest), no tool grasp can, and O+C says so at once."""

from __future__ import annotations

from itertools import islice

import numpy as np

from ... import _core
from ...grasps.database import grasp_database
from ...world.scene import TABLE_TOP
from ..cell import SLIDER_OBJECT, TOOL_OBJECT, WorkCell
from ..measure import grasp_use
from ..sequence import arms_at
from ..types import PlanState
from .candidates import VERDICTS, Verdict, slider_candidates, slider_placements, turned_grasp
from .laid_cable import arm_links
from .omms_room import slider_rest_pose
from .release import other_branches

# Slider grasps, evenly over its database, tried at the last goal: each is
# tried in every turn about the cable and every relaxed placement, so a
# few cover the ways a hand can hold it there.
PROBED_SLIDER_GRASPS = 12
BRANCHES_TRIED = 2  # other IK branches of the last goal judged per tool grasp
PROBED_WITH_THE_TOOL_FREE = 16  # slider grasps tried once per task, the tool free at the last goal


def holdable_with_the_tool_free(cell: WorkCell, task, arm: str, slider_arm: str, clock) -> tuple[bool, dict]:
    """Could the cable arm hold the slider at the last goal (Eq. 5 or a
    relaxed placement, arm and cable clear) were the tool standing there by
    itself, the tool arm (`arm`) out of the way? Returns (answer, {reason:
    count}) over the slider grasps tried. A_cc is not judged: it depends on
    the grasp."""
    robot, scene = cell.robot, cell.scene
    # The tool arm is left in the scene at home but nothing may meet it: at
    # home it could stand where the tool or the cable arm would be.
    tool_arm_links = arm_links(robot, arm)
    others = [TOOL_OBJECT, SLIDER_OBJECT] + arm_links(robot, slider_arm)
    allowed = [(a, b) for a in tool_arm_links for b in others]
    pose = task.goals[-1][1]
    database = grasp_database(cell.slider, robot, slider_arm)
    placements, lift_z = slider_placements(cell.tool.tail_normal, task.planner["alpha_s"], relaxed=True, steep=True)
    gripper = robot.gripper(slider_arm)
    touch = list(gripper.finger_links + gripper.body_links)
    all_arms = np.concatenate([robot.home(a) for a in robot.arms])[None]
    if SLIDER_OBJECT not in scene.objects:
        scene.add_object(SLIDER_OBJECT, cell.slider.shapes, np.eye(4), offsets=cell.slider.offsets)
    reasons = {}
    scene.move_object(TOOL_OBJECT, pose)
    scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT] + touch + tool_arm_links,
                    robot_margin=cell.held_cable_robot_margin)
    for a, b in allowed:
        scene.allow_collision(a, b)
    try:
        for g in np.unique(np.linspace(0, len(database) - 1, PROBED_WITH_THE_TOOL_FREE).astype(int)):
            clock.require("judging where the slider can be held at the last goal")
            out = _core.slider_candidates(
                scene.core, slider_arm, SLIDER_OBJECT, touch, pose[None], all_arms, cell.tool.tail,
                cell.tool.tail_normal, cell.anchor, placements, lift_z,
                TABLE_TOP + float(task.planner.get("slider_clearance", 0.05)), turned_grasp(database.tcp_in_object[g]),
                np.linalg.inv(database.tcp_in_object[g]), robot.home(slider_arm), cell.cable_shape, max_skip=1)
            clock.count("ik_calls", int(out.ik_calls))
            verdict = Verdict(int(out.verdict[0]))
            if verdict == Verdict.kept:
                return True, reasons
            reasons[VERDICTS[verdict]] = reasons.get(VERDICTS[verdict], 0) + 1
        return False, reasons
    finally:
        for a, b in allowed:
            scene.disallow_collision(a, b)
        scene.set_cable(radius=cell.cable_radius)
        scene.detach(SLIDER_OBJECT)
        scene.move_object(TOOL_OBJECT, task.initial_tool_pose)
        scene.move_object(SLIDER_OBJECT, slider_rest_pose(cell, task))


def _held_at(cell: WorkCell, arm: str, slider_arm: str, q_tool: np.ndarray, pose: np.ndarray) -> PlanState:
    robot = cell.robot
    return PlanState(arms_at(robot, arm, q_tool, robot.home(slider_arm)), pose, arm, 0, None,
                     cell.straight_cable(pose[None])[0], "transfer")


def slider_holdable(cell: WorkCell, task, arm: str, slider_arm: str, k: int, q_tool: np.ndarray,
                    alpha_s: float, clock, steep: bool = False) -> np.ndarray | None:
    """Can the cable arm hold the slider (Eq. 5 or a relaxed placement, with
    `steep` its steep tilts too, A_cc within the threshold, the cable clear)
    with the tool arm at `q_tool` holding tool grasp k at the last goal?
    The unit direction T -> S in the tool frame of the first hold found, or
    None."""
    robot, scene = cell.robot, cell.scene
    pose = task.goals[-1][1]
    state = _held_at(cell, arm, slider_arm, q_tool, pose)
    use = grasp_use(cell, arm, k)
    database = grasp_database(cell.slider, robot, slider_arm)
    probed = np.unique(np.linspace(0, len(database) - 1, PROBED_SLIDER_GRASPS).astype(int))
    try:
        for g in probed:
            clock.require("judging where the slider can be held at the last goal")
            c = slider_candidates(cell, [state], use, slider_arm, slider_grasp=int(g), alpha_s=alpha_s,
                                  threshold=np.radians(task.planner["threshold_deg"]),
                                  clearance=task.planner.get("slider_clearance", 0.05), relaxed=True, max_skip=1,
                                  steep=steep)
            clock.count("ik_calls", c.ik_calls)
            if c.kept[0]:
                along = pose[:3, :3].T @ (c.positions[0] - cell.tail_world(pose))
                return along / np.linalg.norm(along)
        return None
    finally:
        scene.move_object(TOOL_OBJECT, task.initial_tool_pose)
        scene.move_object(SLIDER_OBJECT, slider_rest_pose(cell, task))


def holdable_last_goal(cell: WorkCell, task, arm: str, slider_arm: str, k: int, q_goals: np.ndarray,
                       alpha_s: float, clock) -> tuple[np.ndarray, bool, np.ndarray] | None:
    """(`q_goals`, with the last configuration replaced by another IK branch
    of the same pose where needed, whether the hold there needs the steep
    tilts, and its direction T -> S in the tool frame) such that the cable
    arm can hold the slider at the last goal; None when none tried allows
    it. Every branch is tried without the
    steep tilts before any with them: a branch that leaves the cable
    straighter behind the tail is the better hold."""
    scene = cell.scene
    branches = None
    for steep in (False, True):
        along = slider_holdable(cell, task, arm, slider_arm, k, q_goals[-1], alpha_s, clock, steep)
        if along is not None:
            return q_goals, steep, along
        if branches is None:
            scene.attach(TOOL_OBJECT, arm, cell.grasps[arm].object_in_tcp[k])
            try:
                branches = list(islice(other_branches(cell, arm, slider_arm, q_goals[-1], clock, rng_seed=k),
                                       BRANCHES_TRIED))
            finally:
                scene.detach(TOOL_OBJECT)
                scene.move_object(TOOL_OBJECT, task.initial_tool_pose)
        for q in branches:
            along = slider_holdable(cell, task, arm, slider_arm, k, q, alpha_s, clock, steep)
            if along is not None:
                out = np.array(q_goals, copy=True)
                out[-1] = q
                return out, steep, along
    return None
