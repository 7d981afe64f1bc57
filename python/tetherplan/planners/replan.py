"""Plan a searched sequence, and search again without what failed: the loop
the handover and regrasp planners share. A graph search proposes a
sequence of steps (holders and handovers, grasps and table placements); its
motions are planned; a step whose motion cannot be planned is banned and the
graph searched again, up to MAX_REPLANS times."""

from __future__ import annotations

from typing import Any, Callable

from ..errors import PlanningError
from .measure import measure_acc, record_collisions
from .sequence import segments_to_states
from .types import StageClock

MAX_REPLANS = 8


def first_feasible(clock: StageClock, search: Callable[[set], Any], attempt: Callable[[Any, int], Any],
                   ban: Callable[[PlanningError, Any], Any] | None = None, banned: set | None = None,
                   attempts: int = MAX_REPLANS) -> tuple[Any, list[str]]:
    """(what `attempt(found, k)` returned for the first sequence whose motions
    plan, or None, and the failures met on the way), after at most
    `attempts` sequences. `search(banned)` gives a sequence or None when none
    is left; `ban(exc, found)` the step to ban after a failure, by default
    the step the error names; `banned`: steps banned before (added to)."""
    banned = set() if banned is None else banned
    failures: list[str] = []
    for k in range(attempts):
        with clock.stage("graph_search"):
            found = search(banned)
        if found is None:
            break
        try:
            return attempt(found, k), failures
        except PlanningError as exc:
            banned.add(ban(exc, found) if ban else getattr(exc, "step", None))
            failures.append(str(exc))
    return None, failures


def unplanned_reason(what: str, failures: list[str]) -> str:
    """Why no sequence was planned: `what` none reaches, and the first
    motions that could not be planned on the way."""
    if failures:
        return f"{what}; motions that could not be planned: {'; '.join(failures[:3])}"
    return what


def planned_states(cell, task, segments, clock: StageClock):
    """(states, grasps) of a planned sequence's segments, A_cc measured and
    collisions recorded."""
    states, grasps = segments_to_states(cell, segments, task.initial_tool_pose)
    measure_acc(cell, states, grasps, clock)
    record_collisions(cell, states, grasps, task.initial_tool_pose, clock)
    return states, grasps
