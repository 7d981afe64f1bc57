"""CMMS candidates and discarding (SPEC §6.1-6.2): for every state of a
tool-holding path, the slider position of the paper's Eq. 5 and whether the
cable-holding arm can hold the slider there. One core call does the whole
path (IK over the slider grasps seeded from the neighbour's solution,
left-arm and cable collisions); A_cc with the cable through the slider is
then computed over the whole path in one more call, and states over the
threshold are discarded too. The connection of kept states into a motion is
the next stage and is not built here yet."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from . import acc as acc_metric
from .cell import TOOL_OBJECT, WorkCell
from .grasps import grasp_database
from .plan_types import GraspUse, PlanState
from .scene import TABLE_TOP

SLIDER_OBJECT = "slider"
SLIDER_GRASPS = 48   # an even subsample of the slider's grasp database, tried per state
VERDICTS = {
    0: "kept",
    1: "no IK solution for any slider grasp within the joint limits",
    2: "the cable-holding arm or the slider collides",
    3: "a cable segment collides with the robot or the environment",
    4: "A_cc over the threshold",
}


@dataclass
class SliderCandidateSet:
    positions: np.ndarray      # (N, 3) slider centres S
    slider_poses: np.ndarray   # (N, 4, 4), z along the cable towards the anchor
    grasp: np.ndarray          # (N,) index into `tcp_in_slider`, -1 when discarded
    tcp_in_slider: np.ndarray  # (G, 4, 4) the slider grasps tried
    q: np.ndarray              # (N, dof) the cable arm's solution, NaN rows when discarded
    verdict: np.ndarray        # (N,) keys of VERDICTS
    acc: np.ndarray            # (N,) A_cc with the cable through S
    ik_calls: int
    collision_checks: int

    @property
    def kept(self) -> np.ndarray:
        return self.verdict == 0

    def reasons(self) -> dict[str, int]:
        values, counts = np.unique(self.verdict, return_counts=True)
        return {VERDICTS[int(v)]: int(c) for v, c in zip(values, counts)}


def slider_candidates(cell: WorkCell, states: list[PlanState], grasp: GraspUse, slider_arm: str,
                      alpha_s: float = 0.12, threshold: float = acc_metric.ACC_THRESHOLD,
                      clearance: float = 0.05, grasps: int = SLIDER_GRASPS) -> SliderCandidateSet:
    """Candidates for `states` (all held by `grasp`), the slider held by
    `slider_arm`, with the other arm following the states' own joints."""
    robot, scene = cell.robot, cell.scene
    if any(s.holding_arm != grasp.arm for s in states):
        raise ValueError("states: every state must hold the tool with the given grasp")
    database = grasp_database(cell.slider, robot, slider_arm)
    pick = np.unique(np.linspace(0, len(database) - 1, min(grasps, len(database))).astype(int))
    tcp_in_slider = database.tcp_in_object[pick]
    gripper = robot.gripper(slider_arm)
    touch = list(gripper.finger_links + gripper.body_links)
    if SLIDER_OBJECT not in scene.objects:
        scene.add_object(SLIDER_OBJECT, cell.slider.shapes, np.eye(4), offsets=cell.slider.offsets)
    tool_poses = np.array([s.tool_pose for s in states])
    all_arms = np.array([np.concatenate([s.q_right, s.q_left]) for s in states])
    scene.attach(TOOL_OBJECT, grasp.arm, grasp.tool_in_tcp)
    # The cable runs through the slider and between the fingers holding it.
    scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT] + touch)
    try:
        out = _core.slider_candidates(
            scene._scene, slider_arm, SLIDER_OBJECT, touch, tool_poses, all_arms, cell.tool.tail,
            cell.tool.tail_normal, cell.anchor, float(alpha_s), TABLE_TOP + float(clearance), tcp_in_slider,
            robot.home(slider_arm))
    finally:
        scene.set_cable(radius=cell.cable_radius)
        scene.detach(SLIDER_OBJECT, robot.home(robot.arms[0]), robot.home(robot.arms[1]))
        scene.detach(TOOL_OBJECT, robot.home(robot.arms[0]), robot.home(robot.arms[1]))
        scene.move_object(TOOL_OBJECT, states[0].tool_pose)
    positions = np.asarray(out["positions"])
    acc = acc_metric.angle_accumulation(tool_poses, positions, cell.tool.tail, cell.tool.tail_normal,
                                        grasp.u, grasp.beta).acc
    verdict = np.asarray(out["verdict"]).copy()
    verdict[(verdict == 0) & (acc > threshold)] = 4
    grasp_index = np.where(verdict == 0, np.asarray(out["grasp"]), -1)
    q = np.asarray(out["q"]).copy()
    q[verdict != 0] = np.nan
    return SliderCandidateSet(positions, np.asarray(out["slider_poses"]), grasp_index, tcp_in_slider, q,
                              verdict, acc, int(out["ik_calls"]), int(out["collision_checks"]))
