"""`tetherplan bench paper --quick`: Table I's files and their schema, the
reductions computed from the rows, Fig. 8 written; the tasks ship with the
package."""

import json

import pytest

from tetherplan.cli import main
from tetherplan.paper import PAPER_TABLE_I, TASKS
from tetherplan.paper.reproduce import reductions


@pytest.fixture(autouse=True)
def grasp_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("TETHERPLAN_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def test_the_six_tasks_ship_with_the_package():
    assert sorted(p.name for p in TASKS.glob("bench*.yaml")) == [f"bench{i}.yaml" for i in range(1, 7)]


def test_quick_table1_and_fig8(tmp_path, capsys):
    assert main(["bench", "paper", "--quick", "--out", str(tmp_path), "--quiet"]) == 0
    data = json.loads((tmp_path / "table1.json").read_text())
    rows = data["rows"]
    assert {(r["bench"], r["planner"]) for r in rows} == {(4, "omms+cmms"), (4, "omms"), (4, "handover")}
    for r in rows:
        assert {"bench", "planner", "max_acc_deg", "mean_acc_deg", "success", "planning_time"} <= set(r)
        assert r["success"] and r["check_ok"]
        assert (r["paper_max_acc_deg"], r["paper_mean_acc_deg"]) == PAPER_TABLE_I[r["planner"]][3]
    assert data["reductions"] == json.loads(json.dumps(reductions(rows)))
    table = (tmp_path / "table1.md").read_text()
    assert "| 4 | O+C |" in table and "the paper 63 %" in table
    assert (tmp_path / "fig8.png").read_bytes()[:4] == b"\x89PNG"


def test_reductions_by_hand():
    rows = [{"bench": 1, "planner": "omms+cmms", "success": True, "max_acc_deg": 10.0},
            {"bench": 1, "planner": "omms", "success": True, "max_acc_deg": 40.0},
            {"bench": 1, "planner": "handover", "success": False, "max_acc_deg": None}]
    r = reductions(rows)
    assert r["vs_O"]["ours_mean"] == pytest.approx(0.75)
    assert r["vs_H"]["ours_mean"] is None
    assert r["vs_O"]["paper_mean"] == pytest.approx(1 - 27.61 / 42.43)
