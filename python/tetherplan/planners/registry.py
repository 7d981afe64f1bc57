"""Plan a task file with a named planner and produce its result dict."""

from __future__ import annotations

from tqdm import tqdm

from ..errors import TaskError
from ..io.result import result_dict
from ..io.task import load_task
from .cell import build_cell
from .handover import plan_handover
from .regrasp.cmms import plan_cmms_or_regrasp
from .regrasp.planner import plan_omms_or_regrasp
from .types import StageClock

# The planners by the names task files, results and the command line use.
PLANNERS = {"omms": plan_omms_or_regrasp, "handover": plan_handover, "omms+cmms": plan_cmms_or_regrasp}


def _progress_bar(quiet: bool, name: str, planner: str):
    """A tqdm bar on stderr counting planner stages (IK batches, RRT queries,
    checks); off when quiet or when stderr is not a terminal."""
    return tqdm(desc=f"{name} [{planner}]", unit=" stage", disable=quiet or None, leave=False)


def plan_task(task_or_path, planner: str = "omms", quiet: bool = True, allow_large: bool = False) -> dict:
    """`allow_large`: read a task file over the size or obstacle limits
    (tetherplan.geometry.bounds)."""
    task = load_task(task_or_path, allow_large=allow_large) if not hasattr(task_or_path, "goals") else task_or_path
    bar = _progress_bar(quiet, task.name, planner)

    def on_stage(stage: str):
        bar.set_postfix_str(stage, refresh=False)
        bar.update(1)

    try:
        # The budget is for the whole plan: building the work cell (its
        # grasp databases) counts too.
        clock = StageClock(on_stage, budget=task.planner.get("time_budget"))
        on_stage("work cell and grasps")
        with clock.stage("work_cell"):
            cell = build_cell(task)
        if planner not in PLANNERS:
            raise TaskError(f"planner: {planner!r} is not available (known: {', '.join(PLANNERS)})")
        plan = PLANNERS[planner](cell, task, clock)
    finally:
        bar.close()
    return result_dict(plan, task, cell)
