"""What a plan is judged by, computed once its states exist: A_cc along each
stretch held by one grasp, and the named collisions and cable contacts of
every state, each from batched core calls."""

from __future__ import annotations

import numpy as np

from ..cable import acc as acc_metric
from .cell import SLIDER_OBJECT, TOOL_OBJECT, WorkCell
from .types import GraspUse, PlanState, StageClock


def grasp_use(cell: WorkCell, arm: str, grasp_index: int) -> GraspUse:
    tool = cell.tool
    object_in_tcp = cell.grasps[arm].object_in_tcp[grasp_index]
    # The TCP of a grasp across the tool lies on the tool's axis (often the
    # tail axis too), so the side of the hand is taken at the flange, the
    # centre of the palm behind the fingers. A grasp from the tool's end puts
    # the palm on the axis as well; the hand is then on the side of its
    # +y finger (the jaw opening direction), a documented convention.
    gripper = cell.robot.gripper(arm)
    flange = np.array([0.0, 0.0, -gripper.tcp_from_flange])
    finger = np.array([0.0, gripper.stroke / 2, 0.0])
    try:
        u = acc_metric.side_axis(object_in_tcp, tool.tail, tool.tail_normal, hand_point=flange)
    except ValueError:
        u = acc_metric.side_axis(object_in_tcp, tool.tail, tool.tail_normal, hand_point=finger)
    beta = acc_metric.grasp_angle(cell.robot, arm, object_in_tcp, tool.tail, tool.tail_normal)
    return GraspUse(arm, object_in_tcp, float(beta), np.asarray(u))


def _runs(states: list[PlanState]):
    """Maximal stretches of consecutive states held with the same grasp."""
    start = None
    for i, s in enumerate(states + [None]):
        key = None if s is None else s.grasp
        if start is not None and key != states[start].grasp:
            yield start, i
            start = None
        if start is None and key is not None:
            start = i


def measure_acc(cell: WorkCell, states: list[PlanState], grasps: list[GraspUse], clock: StageClock) -> None:
    """A_cc for the holding hand. The unwrapped angle starts afresh whenever
    the grasp changes (a handover): accumulation is around the hand that
    holds the tool."""
    with clock.stage("acc"):
        for start, end in _runs(states):
            run = states[start:end]
            grasp = grasps[run[0].grasp]
            poses = np.array([s.tool_pose for s in run])
            # The first cable anchor after T: the slider when it is on the
            # cable, else the anchor (SPEC §4; a rope has points of its own
            # between T and S or F).
            carried = cell.cable_mode == "fixed" and cell.slack_model == "rope"
            anchors = np.array([s.slider if s.slider is not None else cell.anchor if carried else s.cable[1]
                                for s in run])
            r = acc_metric.angle_accumulation(poses, anchors, cell.tool.tail, cell.tool.tail_normal,
                                              grasp.u, grasp.beta)
            for s, b, phi, a, ee, tool in zip(run, r.bending, r.phi_unwrapped, r.acc, r.acc_ee, r.acc_tool):
                s.bending, s.phi_unwrapped, s.acc, s.acc_ee, s.acc_tool = map(float, (b, phi, a, ee, tool))


def _taking_hand(cell: WorkCell, states: list[PlanState], idx: list[int], first_take: int | None) -> list[str]:
    """The gripper links of the hand that takes the resting slider, for
    states before it does, with a rope: a limp cable leaves the bore and
    bends at once, and the fingers closing round the slider meet it there,
    as they do the cable through it once they hold it. Empty otherwise (the
    other hand, and every state after the take, are checked in full)."""
    if cell.cable_mode != "fixed" or cell.slack_model != "rope" or first_take is None or idx[-1] >= first_take:
        return []
    g = cell.robot.gripper(states[first_take].slider_arm)
    return list(g.finger_links + g.body_links)


def record_collisions(cell: WorkCell, states: list[PlanState], grasps: list[GraspUse],
                      start_pose: np.ndarray, clock: StageClock) -> None:
    """Named collisions (robot, tool, environment) and cable contacts outside
    the ignore zones, per state. States are grouped by how the tool is held
    (free, or by which grasp, with or without the second hand on it)."""
    robot, scene = cell.robot, cell.scene

    groups: dict = {}
    for i, s in enumerate(states):
        # A slider resting on the cable (not held) is placed per group.
        free_slider = None if s.slider_pose is None or s.slider_arm is not None else tuple(np.round(s.slider_pose, 9).ravel())
        # A free tool rests where its state puts it: at the start, or on a table placement.
        groups.setdefault((s.grasp, s.both_hands, s.slider_arm, free_slider, len(s.cable), s.placement), []).append(i)
    first_take = next((i for i, s in enumerate(states) if s.slider_arm is not None), None)
    for (grasp_id, both, slider_arm, free_slider, *_), idx in groups.items():
        allowed = []
        if free_slider is not None:
            # Resting or clamped, the slider sits on the cable: the cable
            # through its hole is no contact.
            scene.move_object(SLIDER_OBJECT, states[idx[0]].slider_pose)
            scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT] + _taking_hand(cell, states, idx, first_take))
        if slider_arm is not None:
            g = robot.gripper(slider_arm)
            touch = list(g.finger_links + g.body_links)
            hand = robot.fk(slider_arm, states[idx[0]].q[slider_arm])
            scene.attach(SLIDER_OBJECT, slider_arm, np.linalg.inv(hand) @ states[idx[0]].slider_pose, touch)
            scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT] + touch)
        if grasp_id is None:
            scene.move_object(TOOL_OBJECT, states[idx[0]].tool_pose)
        else:
            g = grasps[grasp_id]
            scene.attach(TOOL_OBJECT, g.arm, g.tool_in_tcp)
            if both:
                other = next(a for a in robot.arms if a != g.arm)
                gr = robot.gripper(other)
                allowed = list(gr.finger_links + gr.body_links)
                for link in allowed:
                    scene.allow_collision(TOOL_OBJECT, link)
        qs = {a: np.array([states[i].q[a] for i in idx]) for a in robot.arms}
        _, pairs = scene.check_states(qs, np.array([states[i].cable for i in idx]))
        clock.count("collision_checks", len(idx))
        for i, ps in zip(idx, pairs):
            states[i].collisions = [list(p) for p in ps if "cable" not in p]
            states[i].cable_contacts = [list(p) for p in ps if "cable" in p]
        for link in allowed:
            scene.disallow_collision(TOOL_OBJECT, link)
        if grasp_id is not None:
            scene.detach(TOOL_OBJECT)
        scene.set_cable(radius=cell.cable_radius)
        if slider_arm is not None:
            scene.detach(SLIDER_OBJECT)
        if slider_arm is not None or free_slider is not None:
            # The slider's own pose is the next group's business; park it
            # where the recorded states place it last.
            scene.move_object(SLIDER_OBJECT, states[idx[-1]].slider_pose)
    scene.move_object(TOOL_OBJECT, start_pose)
