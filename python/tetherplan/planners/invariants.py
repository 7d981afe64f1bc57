"""What every plan must be before a planner may call it a success: the
structural invariants that `tetherplan check` tests on the file, asserted
on the plan itself. A plan that breaks one becomes a failure that names
what broke, never a success."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..cable.rope import length_allowance
from .cell import WorkCell
from .types import Plan

POSE_TOLERANCE = 1e-6      # m and rotation-matrix entries, as the checker's
GOAL_TOLERANCE = 1e-4      # a goal counts as reached within this, as the checker's
TOOL_STEP = 0.03           # m: more than a joint step can carry the tool between two states
TOOL_TURN = 0.1            # rad, likewise
MAX_LISTED = 3


def _continuity(cell: WorkCell, plan: Plan, resolution: float) -> list[str]:
    out = []
    for arm in cell.robot.arms:
        q = np.array([s.q[arm] for s in plan.states])
        steps = np.abs(np.diff(q, axis=0)).max(axis=1) if len(q) > 1 else np.zeros(0)
        out += [f"states {i}-{i + 1}: the {arm} arm jumps {steps[i]:.4f} rad (resolution {resolution})"
                for i in np.flatnonzero(steps > resolution + 1e-9)[:MAX_LISTED]]
    poses = np.array([s.tool_pose for s in plan.states])
    if len(poses) > 1:
        moves = np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1)
        cos = (np.einsum("nij,nij->n", poses[:-1, :3, :3], poses[1:, :3, :3]) - 1) / 2
        turns = np.arccos(np.clip(cos, -1, 1))
        out += [f"states {i}-{i + 1}: the tool jumps {moves[i]:.3f} m / {turns[i]:.3f} rad"
                for i in np.flatnonzero((moves > TOOL_STEP) | (turns > TOOL_TURN))[:MAX_LISTED]]
    return out


def _tool_in_hand(cell: WorkCell, plan: Plan, start_pose: np.ndarray) -> list[str]:
    """Held, the tool is where the holding hand's grasp puts it; free, it
    rests at its start pose or at the table placement the state names."""
    out = []
    for i, s in enumerate(plan.states):
        if s.holding_arm is None and s.placement is not None:
            expected = plan.placements[s.placement].pose
        elif s.holding_arm is None:
            expected = start_pose
        else:
            expected = cell.robot.fk(s.holding_arm, s.q[s.holding_arm]) @ plan.grasps[s.grasp].tool_in_tcp
        err = np.abs(expected - s.tool_pose).max()
        if err > POSE_TOLERANCE:
            where = (f"the {s.holding_arm} hand's grasp" if s.holding_arm else
                     f"placement {s.placement}" if s.placement is not None else "its start pose")
            out.append(f"state {i}: the tool is {err:.2e} away from {where}")
            if len(out) == MAX_LISTED:
                break
    return out


def _goals_in_order(plan: Plan, goals) -> list[str]:
    i = 0
    for name, target in goals:
        while i < len(plan.states) and not (plan.states[i].holding_arm is not None and
                                             np.abs(plan.states[i].tool_pose - target).max() < GOAL_TOLERANCE):
            i += 1
        if i == len(plan.states):
            return [f"goal {name}: the tool never reaches it (in order)"]
    return []


def _cable(cell: WorkCell, plan: Plan) -> list[str]:
    """The cable runs from T to its anchor, through the slider wherever the
    state places one on it, and a fixed-end cable is no longer than it is
    (as the checker has it)."""
    out = []
    fixed = cell.cable_mode == "fixed"
    for i, s in enumerate(plan.states):
        cable = np.asarray(s.cable)
        if np.linalg.norm(cable[0] - cell.tail_world(s.tool_pose)) > POSE_TOLERANCE:
            out.append(f"state {i}: the cable does not start at the tail point T")
        elif np.linalg.norm(cable[-1] - cell.anchor) > POSE_TOLERANCE:
            out.append(f"state {i}: the cable does not end at its anchor")
        elif s.slider is not None and not (np.linalg.norm(cable - s.slider, axis=1) < POSE_TOLERANCE).any():
            out.append(f"state {i}: the cable does not pass through the slider")
        elif fixed and len(cable) > 2 and (length := np.linalg.norm(np.diff(cable, axis=0), axis=1).sum()) > \
                cell.cable_length + length_allowance(cell.slack_model) + POSE_TOLERANCE:
            out.append(f"state {i}: the modelled cable is {length:.3f} m, longer than the cable ({cell.cable_length} m)")
        if len(out) == MAX_LISTED:
            break
    return out


def cable_robot_contacts(cell: WorkCell, states) -> str:
    """The states whose modelled cable touches the robot (as recorded in
    their cable contacts), named with the first state and link; empty when
    none does."""
    return _cable_contacts(states, set(cell.robot.link_names), "the robot")


def cable_obstacle_contacts(cell: WorkCell, states) -> str:
    """The same for the task's obstacles (the table included)."""
    links = set(cell.robot.link_names)
    others = {n for s in states for pair in s.cable_contacts for n in pair} - links - {"cable", "tool", "slider"}
    return _cable_contacts(states, others, "an obstacle")


def _cable_contacts(states, names: set, what: str) -> str:
    touching = [(i, sorted({n for pair in s.cable_contacts for n in pair if n in names}))
                for i, s in enumerate(states)]
    touching = [(i, names) for i, names in touching if names]
    if not touching:
        return ""
    first, names = touching[0]
    every = sorted({n for _, ns in touching for n in ns})
    return (f"the modelled cable touches {what} in {len(touching)} of {len(states)} states, first at state "
            f"{first} ({states[first].phase}: {', '.join(names)}; in all: {', '.join(every)})")


def structural_problems(cell: WorkCell, task, plan: Plan) -> list[str]:
    """Every broken invariant of `plan`, empty when it has none."""
    if not plan.states:
        return ["the plan has no states"]
    home = [f"state 0: the {a} arm does not start at home" for a in cell.robot.arms
            if np.abs(plan.states[0].q[a] - cell.robot.home(a)).max() > 1e-9]
    return (home + _continuity(cell, plan, task.planner["resolution"])
            + _tool_in_hand(cell, plan, task.initial_tool_pose)
            + _goals_in_order(plan, task.goals) + _cable(cell, plan) + _recorded_collisions(plan))


def _recorded_collisions(plan: Plan) -> list[str]:
    """States whose own recorded collisions are not empty (the checker
    refuses them too): a cable carried through the plan after it was
    planned can carry a let-go slider onto the tool."""
    return [f"state {i}: collisions {s.collisions}" for i, s in enumerate(plan.states) if s.collisions][:MAX_LISTED]


def checked(cell: WorkCell, task, plan: Plan, cable_clear: bool = False) -> Plan:
    """`plan` if it keeps every invariant, else the same plan as a failure
    whose reason lists what broke. With `cable_clear` (a planner that
    manages the cable) a modelled cable touching the robot in any state
    breaks one too."""
    if not plan.success:
        return plan
    problems = structural_problems(cell, task, plan)
    touching = cable_robot_contacts(cell, plan.states) if cable_clear else ""
    problems += [touching] if touching else []
    if not problems:
        return plan
    return replace(plan, success=False,
                   failure_reason=f"{plan.planner} produced a plan that breaks its invariants: " + "; ".join(problems))
