"""Where the cable arm of O+C with regrasps can hold the slider: at a node
of the regrasp graph (probed before a sequence's motions are planned), at
the end of the stretch a retaken grasp is to carry the slider along, and
along the tool's axis where the tool is put down."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...grasps.database import grasp_database
from ..cell import SLIDER_OBJECT
from ..cmms.candidates import slider_candidates
from ..measure import grasp_use
from ..sequence import other_arm
from ..types import PlanState

RANKED = 32   # slider grasps (an even subsample) ranked on the first stretch, and probed at a node


def slider_holdable_at(planner, node) -> bool:
    """Can the cable arm (the other of the node's tool arm, from home)
    hold the slider anywhere the CMMS may put it (relaxed, lifted and
    steep placements, A_cc within the threshold, clear) with any of an
    even subsample of its slider grasps (the one the first stretch's
    ranking draws from), the tool in the node's grasp and pose?"""
    cell, robot, search = planner.cell, planner.cell.robot, planner.search
    kind, j, p, k = node
    arm, slider_arm = k[0], other_arm(robot, k[0])
    if kind == "hold":
        pose = planner.task.initial_tool_pose if j == 0 else planner.task.goals[j - 1][1]
    else:
        pose = search.placements[p].pose
    q = {arm: np.asarray(search.graph.q_of(node), float), slider_arm: robot.home(slider_arm)}
    state = PlanState(q, np.asarray(pose, float), arm, 0, None, np.zeros((2, 3)), "transfer")
    use = grasp_use(cell, arm, k[1])
    database = grasp_database(cell.slider, robot, slider_arm)
    options = dict(planner.options, steep=True)
    try:
        for g in np.unique(np.linspace(0, len(database) - 1, min(RANKED, len(database))).astype(int)):
            found = slider_candidates(cell, [state], use, slider_arm, slider_grasp=int(g), max_skip=1, **options)
            planner.clock.count("ik_calls", found.ik_calls)
            if found.kept[0]:
                return True
        return False
    finally:
        cell.scene.move_object(SLIDER_OBJECT, planner.rest)


def first_unholdable(planner, nodes):
    """The first node after the start of a searched sequence where the
    cable arm cannot hold the slider (slider_holdable_at), or None:
    every stretch through it would fail there, after its motions."""
    for node in nodes[1:]:
        if node not in planner.holdable:
            with planner.clock.stage("slider_hold_probe"):
                planner.holdable[node] = slider_holdable_at(planner, node)
        if not planner.holdable[node]:
            return node
    return None


def holds_at_the_end(planner, ahead, grasps) -> dict:
    """slider grasp -> can the cable arm hold the slider in it at the
    last state of `ahead` (the held states and tool grasp of the stretch
    that follows)?"""
    states, use = ahead
    out = {}
    for g in sorted(grasps):
        found = slider_candidates(planner.cell, states[-1:], use, planner.slider_arm, slider_grasp=int(g), max_skip=1,
                                  **planner.options)
        planner.clock.count("ik_calls", found.ik_calls)
        out[g] = bool(found.kept[0])
    planner.cell.scene.move_object(SLIDER_OBJECT, planner.rest)
    return out


def along_the_axis_at_the_put_down(planner, candidates, held, use, g, slider_in_tcp, q_before):
    """The candidates with the slider at Eq. 5 (the cable straight out of
    the tail along the tool's axis) where the tool is put down, if the
    cable arm can hold it there and it was on a relaxed placement. The
    slider is held there while the tool rests. Held 20 degrees off the
    axis, a replayed screwdriver was put down on its own cable and tipped
    over; held on the axis, the replays tried kept it within 1.4 mm."""
    if not candidates.kept[-1] or candidates.placement[-1] == 0:
        return candidates
    kept = np.flatnonzero(candidates.kept[:-1])
    seed = candidates.q[kept[-1]] if len(kept) else q_before
    options = dict(planner.options, relaxed=False, lifts=())
    end = slider_candidates(planner.cell, held[-1:], use, planner.slider_arm, slider_grasp=g, seed=seed,
                            slider_in_tcp=slider_in_tcp, **options)
    planner.clock.count("ik_calls", end.ik_calls)
    if not end.kept[0]:
        return candidates
    planner.clock.count("put_downs_held_along_the_axis")
    fields = {}
    for name in ("positions", "slider_poses", "grasp", "q", "verdict", "acc", "placement", "cables"):
        values = np.array(getattr(candidates, name), copy=True)
        values[-1] = getattr(end, name)[0]
        fields[name] = values
    return replace(candidates, **fields)
