"""The two exception types users catch."""


class TaskError(ValueError):
    """A task, robot description or model file is missing or malformed.

    The message names the file, the key path inside it and what was expected.
    """


class PlanningError(RuntimeError):
    """A plan could not be found; the message says which stage and why."""


class TimeBudgetSpent(PlanningError):
    """The task's planner.time_budget ran out before a plan was found."""
