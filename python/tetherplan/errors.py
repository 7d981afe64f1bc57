"""The exception types users catch: TaskError for bad input, PlanningError
(and its kinds) for a plan that could not be found."""


class TaskError(ValueError):
    """A task, robot description or model file is missing or malformed.

    The message names the file, the key path inside it and what was expected.
    """


class PlanningError(RuntimeError):
    """A plan could not be found; the message says which stage and why."""


class TimeBudgetSpent(PlanningError):
    """The task's planner.time_budget ran out before a plan was found."""


class MotionEndInvalid(PlanningError):
    """An arm motion's start or goal is itself in collision or outside the
    planning limits: known before any search, so a caller may try other
    constraints at once."""
