"""The paper's six benchmark tasks plan with both baseline planners, and every
result passes the independent checker."""

from pathlib import Path

import pytest

from tetherplan.check import check_result
from tetherplan.planning import plan_task

TASKS = Path(__file__).resolve().parents[1] / "benchmarks" / "paper" / "tasks"


@pytest.mark.parametrize("planner", ["omms", "handover"])
@pytest.mark.parametrize("number", range(1, 7))
def test_benchmark_plans_and_checks(number, planner):
    result = plan_task(TASKS / f"bench{number}.yaml", planner)
    summary = result["summary"]
    assert summary["success"], summary["failure_reason"]
    report = check_result(result)
    assert report.ok, report.problems[:5]
    assert report.checked["acc_states"] > 0
    goals = [s for s in result["task"]["goals"]]
    assert len(goals) == 3
