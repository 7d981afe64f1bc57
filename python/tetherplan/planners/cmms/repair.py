"""A stretch of the CMMS that no timed bridge crosses, crossed by moving the
tool arm differently (core dual_bridge): both arms planned together from
a kept state before the stretch to one after it, the tool in one hand and
the slider in the other, the cable T -> S -> anchor clear and its bend at
T bounded. The timed bridge (connect.py) moves only the cable arm against
the tool arm's OMMS motion; where that motion turns the tail through
every place the slider could be (the tool arm's own hand sweeping where
the cable was a state before), no slider motion exists at all, and the
tool must take another way between the two states. The window never
spans a goal: the tool still reaches every goal where the OMMS put it."""

from __future__ import annotations

import numpy as np

from ... import _core
from ...errors import PlanningError
from ..cell import WorkCell

# (held states back, held states ahead) of the stretch a repair starts and
# ends at, tried in turn: a short detour first, then room for a longer one.
REPAIR_WINDOWS = ((6, 6), (20, 20))
# Tree nodes per repair: a budget of work, not of time (the same plan on a
# quiet machine and a loaded one), as for the timed bridges.
REPAIR_NODES = 20000
# A held state whose tool pose is within this of a goal's (largest entry of
# the 4x4 difference) is at that goal: ten times the checker's own
# tolerance (invariants.GOAL_TOLERANCE), so that no state the checker
# counts as reaching a goal is taken for one a repair may cross.
GOAL_TOLERANCE = 1e-3


def dual_bridge(cell: WorkCell, tool_arm: str, cable_arm: str, start, goal, tool_in_tcp, slider_in_tcp,
                max_bend: float, resolution: float, time_limit: float, seed: int, max_nodes: int = REPAIR_NODES,
                bounds=None):
    """Both arms from `start` to `goal` ((tool arm's joints, cable arm's)
    each), within `bounds` (connect.SliderBounds) at the slider if given:
    (M, dof_tool + dof_cable) states after the start, or PlanningError with
    the reason. The scene must hold the tool and the
    slider attached to their hands."""
    robot = cell.robot
    all_arms = np.concatenate([robot.home(a) for a in robot.arms])
    out = _core.dual_bridge(cell.scene.core, tool_arm, cable_arm, np.asarray(start, float), np.asarray(goal, float),
                            all_arms, np.asarray(tool_in_tcp, float), cell.tool.tail, cell.tool.tail_normal,
                            cell.anchor, np.asarray(slider_in_tcp, float), cell.cable_shape, float(max_bend),
                            float(resolution), float(time_limit), int(seed), int(max_nodes),
                            *((np.pi, np.pi / 2) if bounds is None else bounds.args))
    if out.status != _core.PlanStatus.ok:
        raise PlanningError(out.reason)
    return out.q, int(out.validity_checks)


def goal_states(held, goals) -> list[int]:
    """Indices of the held states at which the tool is at one of `goals`
    (4x4 poses): the states a repair may start or end at, never cross."""
    poses = np.array([s.tool_pose for s in held])
    at = set()
    for g in goals:
        at.update(int(i) for i in np.flatnonzero(np.abs(poses - g).max(axis=(1, 2)) < GOAL_TOLERANCE))
    return sorted(at)


def repair_window(starts: np.ndarray, ends: np.ndarray, prev_index: int, index: int, goals: list[int],
                  back: int, ahead: int, last: int) -> tuple[int, int] | None:
    """(s, e): where a repair over the gap prev_index -> index (kept states;
    prev_index -1: the cable arm where it held the slider before the path)
    starts and ends: s one of `starts` (the held states the motion so far
    passes through with the slider on a candidate, the ends of its
    crossings) or -1, about `back` states before the gap; e one of `ends`
    (the kept states from `index` on), about `ahead` after it; no goal
    state strictly between. None when a goal lies inside the gap itself:
    the tool must reach it there, where the slider has no hold to plan
    both arms to."""
    if any(prev_index < g < index for g in goals):
        return None
    floor = max([g for g in goals if g <= prev_index], default=-1)
    ceiling = min([g for g in goals if g >= index], default=last)
    starts = np.asarray(starts, int)
    starts = starts[(starts >= max(prev_index - back, floor)) & (starts <= prev_index)]
    s = int(starts[0]) if len(starts) else -1   # none before: the gap starts the path
    ends = np.asarray(ends, int)
    ends = ends[(ends >= index) & (ends <= min(index + ahead, ceiling))]
    e = int(ends[-1]) if len(ends) else int(index)
    return s, e
