"""`tetherplan bench paper --quick`: Table I's and Table II's files and
their schema, the reductions and the trial verdicts computed from the rows,
Fig. 8 written; the boxes of Table II seeded and well placed; the tasks ship
with the package."""

import json

import numpy as np
import pytest

from tetherplan.cli.main import main
from tetherplan.paper import PAPER_TABLE_I, TASKS, table2, table2_boxes
from tetherplan.paper.reproduce import reductions
from tetherplan.io.task import load_task


@pytest.fixture(autouse=True)
def grasp_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("TETHERPLAN_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def test_the_six_tasks_ship_with_the_package():
    assert sorted(p.name for p in TASKS.glob("bench*.yaml")) == [f"bench{i}.yaml" for i in range(1, 7)]


@pytest.fixture(scope="module")
def quick_table1(tmp_path_factory):
    """`bench paper --quick --tables 1`'s folder, run once for the tests here."""
    out = tmp_path_factory.mktemp("table1")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TETHERPLAN_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))
        assert main(["bench", "paper", "--quick", "--tables", "1", "--out", str(out), "--quiet"]) == 0
    return out


def test_quick_table1_and_fig8(quick_table1):
    tmp_path = quick_table1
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


def test_quick_table1_on_a_local_ray_gives_the_serial_numbers(quick_table1, tmp_path):
    """The same plans as Ray tasks on a local Ray: every number of
    table1.json but the planning times is the serial run's."""
    pytest.importorskip("ray")
    serial, on_ray = quick_table1, tmp_path / "ray"
    assert main(["bench", "paper", "--quick", "--tables", "1", "--ray", "--out", str(on_ray), "--quiet"]) == 0
    a, b = (json.loads((d / "table1.json").read_text()) for d in (serial, on_ray))
    for row in a["rows"] + b["rows"]:
        assert row.pop("planning_time") > 0
    assert a == b


def test_reductions_by_hand():
    rows = [{"bench": 1, "planner": "omms+cmms", "success": True, "max_acc_deg": 10.0},
            {"bench": 1, "planner": "omms", "success": True, "max_acc_deg": 40.0},
            {"bench": 1, "planner": "handover", "success": False, "max_acc_deg": None}]
    r = reductions(rows)
    assert r["vs_O"]["ours_mean"] == pytest.approx(0.75)
    assert r["vs_H"]["ours_mean"] is None
    assert r["vs_O"]["paper_mean"] == pytest.approx(1 - 27.61 / 42.43)


def test_quick_table2(tmp_path, capsys):
    """One trial: both planners plan it, both results pass the checker, both
    are replayed, and the counts in table2.json follow from the rows."""
    assert main(["bench", "paper", "--quick", "--tables", "2", "--out", str(tmp_path), "--quiet"]) == 0
    data = json.loads((tmp_path / "table2.json").read_text())
    assert data["format"] == "tetherplan.table2/1" and data["quick"] and data["seed"] == table2.SEED
    assert data["paper"] == table2.PAPER_TABLE_II
    rows = data["trials"]
    assert [(r["trial"], r["planner"]) for r in rows] == [(1, "omms"), (1, "omms+cmms")]
    for r in rows:
        assert r["planned"] and r["check_ok"], r["failure_reason"]
        assert r["sim_states"] <= r["states"] and r["sim_states_touching_box"] >= 0
        result = json.loads((tmp_path / "table2" / f"trial01-{r['planner']}.json").read_text())
        assert len(result["states"]) == r["states"]
        assert r["model_states_touching_box"] == table2.model_touches(result, r["box"])
    for planner in ("omms", "omms+cmms"):
        entry = data[planner]
        verdict = table2.judge(next(r for r in rows if r["planner"] == planner))
        assert entry["success"] == verdict["success"] and entry["collisions"] == verdict["collision"]
        assert entry["model_collisions"] == verdict["model_collision"]
    assert data["omms+cmms"]["mean_acc_deg"] == pytest.approx(rows[1]["mean_acc_deg"])
    task = load_task(tmp_path / "table2" / "trial01.yaml")
    assert task.cable.mode == "fixed" and [o["name"] for o in task.obstacles] == ["box"]
    # The box was drawn over the sweep of O's replayed cable on the same
    # trial without it, and clear of the cable laid out at rest.
    assert not load_task(tmp_path / "table2" / "trial01-without-box.yaml").obstacles
    box = rows[0]["box"]
    assert box["sweep_cells"] > 0 and box["swept_states_met"] >= table2_boxes.STATES_MET
    rest, _, _, _ = table2_boxes.start_geometry(table2.task_text(1, None))
    assert table2_boxes.box_distance(rest, box).min() > table2_boxes.START_CLEARANCE
    table = (tmp_path / "table2.md").read_text()
    assert "| O+C |" in table and "7 / 3" in table


def test_boxes_near_the_line_are_seeded_on_the_table_and_clear_at_rest():
    boxes = table2.boxes_near_the_line(4)
    assert boxes == table2.boxes_near_the_line(4)
    assert boxes != table2.boxes_near_the_line(4, seed=table2.SEED + 1)
    cable, _, _, _ = table2_boxes.start_geometry(table2.task_text(0, None))
    for b in boxes:
        assert table2_boxes.on_table(b)
        assert b["center"][2] - b["size"][2] / 2 == pytest.approx(0.897, abs=1e-4)
        assert table2_boxes.box_distance(cable, b).min() > table2_boxes.START_CLEARANCE


def test_swept_cells_are_the_cells_the_cable_passed_through_low_over_the_table():
    top = table2_boxes.TABLE_TOP
    # Lying along x from 0.401 to 0.429, then rising steeply: only the lying
    # stretch and the rise's first few cm are under the sweep height, and
    # the cell the rise starts in keeps the least height the cable had there.
    lying = np.array([[0.401, 0.0051, top + 0.004], [0.429, 0.0051, top + 0.004], [0.429, 0.0051, top + 0.5]])
    cells = table2_boxes.swept_cells([lying, lying + [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(cells, [[0.405, 0.005, 0.004], [0.415, 0.005, 0.004], [0.425, 0.005, 0.004]],
                               atol=1e-9)
    higher = table2_boxes.swept_cells([lying + [0.03, 0.0, 0.02]])
    np.testing.assert_allclose(higher[:, 2], 0.024, atol=1e-9)
    assert table2_boxes.swept_cells([]).shape == (0, 3)


def test_a_box_drawn_over_the_sweep_covers_it_taller_than_the_cable_and_misses_what_it_must():
    top = table2_boxes.TABLE_TOP
    sweep = np.array([[0.405, -0.205, 0.0], [0.415, -0.205, 0.06], [0.605, -0.105, 0.0]])
    far_cable = np.array([[0.0, 0.6, 1.0]])
    tool = np.array([[0.1, 0.5, 1.2]])
    rng = np.random.default_rng(3)

    def covers(box, cell) -> bool:
        point = np.array([*box["over"], top + cell[2]])
        near = np.abs(np.asarray(box["over"]) - cell[:2]).max() <= table2_boxes.SWEEP_CELL / 2 + 1e-4
        return near and table2_boxes.box_distance(point[None], box)[0] < 1e-3 \
            and box["size"][2] >= cell[2] + table2_boxes.OVER_THE_CABLE - 1e-4

    for _ in range(30):
        b = table2_boxes.box_in_sweep(sweep, far_cable, tool, rng)
        assert any(covers(b, c) for c in sweep), b
        assert table2_boxes.on_table(b) and b["draw"] >= 1
        assert b["center"][2] - b["size"][2] / 2 == pytest.approx(top, abs=1e-4)
    # Where the cable at rest lies over the third cell, no box covers that one.
    rest = np.array([[0.605, -0.105, top + 0.005]])
    for _ in range(30):
        b = table2_boxes.box_in_sweep(sweep, rest, tool, rng)
        assert table2_boxes.box_distance(rest, b).min() > table2_boxes.START_CLEARANCE
        assert any(covers(b, c) for c in sweep[:2]), b
    with pytest.raises(table2_boxes.NoAdmissibleBox, match="no sweep"):
        table2_boxes.box_in_sweep(np.zeros((0, 3)), far_cable, tool, rng)
    with pytest.raises(table2_boxes.NoAdmissibleBox, match="stands clear"):
        table2_boxes.box_in_sweep(sweep[2:], rest, tool, rng)


def test_a_box_drawn_over_the_sweep_is_one_the_swept_cable_passes_through_in_enough_states():
    top = table2_boxes.TABLE_TOP
    # The cable lies across x = 0.40 in six states and across x = 0.70 in two.
    across = lambda x: np.array([[x, -0.35, top + 0.004], [x, -0.05, top + 0.004]])  # noqa: E731
    frames = [across(0.40)] * 6 + [across(0.70)] * 2
    cells = table2_boxes.swept_cells(frames)
    far = np.array([[0.0, 0.6, 1.0]])
    rng = np.random.default_rng(5)
    for _ in range(20):
        b = table2_boxes.box_in_sweep(cells, far, far, rng, frames, 0.004)
        assert b["swept_states_met"] >= table2_boxes.STATES_MET == 5
        assert table2_boxes.cables_touching(frames[:6], b, 0.004) == 6
        assert table2_boxes.cables_touching(frames[6:], b, 0.004) == 0
    with pytest.raises(table2_boxes.NoAdmissibleBox, match="meets the swept cable in 5 states"):
        table2_boxes.box_in_sweep(cells, far, far, rng, frames[4:], 0.004)


def test_box_distance_and_on_table_by_hand():
    box = {"center": [0.5, 0.0, 1.0], "size": [0.2, 0.1, 0.1], "yaw": np.pi / 2}
    # Turned a quarter turn, the box is 0.1 deep in x and 0.2 wide in y.
    points = [[0.5, 0.0, 1.0], [0.5, 0.15, 1.0], [0.6, 0.0, 1.0], [0.5, 0.1, 1.1]]
    np.testing.assert_allclose(table2_boxes.box_distance(points, box), [0.0, 0.05, 0.05, 0.05], atol=1e-12)
    assert table2_boxes.on_table({"center": [0.5, 0.0, 0.95], "size": [0.1, 0.1, 0.1], "yaw": 0.0})
    # 0.05 from the table's far edge (x = 0.79): square it fits, turned 45 degrees its corner is over.
    assert table2_boxes.on_table({"center": [0.74, 0.0, 0.95], "size": [0.1, 0.1, 0.1], "yaw": 0.0})
    assert not table2_boxes.on_table({"center": [0.74, 0.0, 0.95], "size": [0.1, 0.1, 0.1], "yaw": np.pi / 4})
