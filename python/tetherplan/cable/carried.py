"""The fixed-end models that carry the cable through a whole plan rather
than state by state (SPEC §6.4): `laid` (cable.laid) and `rope`
(cable.rope). O+C plans each state with the straight line S -> F (laid)
or the catenary (rope), then carries the cable through the whole plan
with one of these and checks it again."""

from __future__ import annotations

from .laid import lay_states
from .rope import rope_states

CARRIED_MODELS = ("laid", "rope")


def carry_states(cell, task, states) -> None:
    """Each state's cable replaced by `cell.slack_model`'s, carried through
    the plan from the layout at the start."""
    if cell.slack_model == "laid":
        lay_states(cell, states)
    elif cell.slack_model == "rope":
        rope_states(cell, states, task.obstacles)
    else:
        raise ValueError(f"slack_model {cell.slack_model!r}: not carried through the plan ({', '.join(CARRIED_MODELS)} are)")
