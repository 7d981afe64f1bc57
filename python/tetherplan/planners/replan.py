"""Plan a searched sequence, and search again without what failed: the loop
the handover and regrasp planners share. A graph search proposes a
sequence of steps (holders and handovers, grasps and table placements); its
motions are planned; a step whose motion cannot be planned is banned and the
graph searched again, up to MAX_REPLANS times."""

from __future__ import annotations

from typing import Any, Callable

from ..errors import PlanningError
from .types import StageClock

MAX_REPLANS = 8


def first_feasible(clock: StageClock, search: Callable[[set], Any], attempt: Callable[[Any, int], Any],
                   ban: Callable[[PlanningError, Any], Any] | None = None) -> tuple[Any, list[str]]:
    """(what `attempt(found, k)` returned for the first sequence whose motions
    plan, or None, and the failures met on the way). `search(banned)` gives
    a sequence or None when none is left; `ban(exc, found)` the step to ban
    after a failure, by default the step the error names."""
    banned: set = set()
    failures: list[str] = []
    for k in range(MAX_REPLANS):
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
