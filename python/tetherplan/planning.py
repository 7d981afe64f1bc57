"""Plan a task file with a named planner and produce its result dict."""

from __future__ import annotations

import sys

from .cell import build_cell
from .errors import TaskError
from .result import result_dict


def _progress(quiet: bool):
    if quiet:
        return lambda message: None
    return lambda message: print(f"  {message}", file=sys.stderr, flush=True)


def plan_task(task_or_path, planner: str = "omms", quiet: bool = True) -> dict:
    from .task import load_task

    say = _progress(quiet)
    task = load_task(task_or_path) if not hasattr(task_or_path, "goals") else task_or_path
    say(f"{task.name}: building the work cell (grasps are cached after the first run)")
    cell = build_cell(task)
    say(f"{task.name}: planning with {planner}")
    if planner == "omms":
        from .omms import plan_omms

        plan = plan_omms(cell, task)
    elif planner == "handover":
        from .handover import plan_handover

        plan = plan_handover(cell, task)
    else:
        raise TaskError(f"planner: {planner!r} is not available (known: omms, handover)")
    say(f"{task.name}: {'done' if plan.success else 'no plan: ' + plan.failure_reason}")
    return result_dict(plan, task, cell)
