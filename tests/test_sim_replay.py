"""Replaying a plan in PyBullet with the simulated cable: the cable stays on
T and in the slider's bore, nothing explodes, the same file gives the same
report, a state that teleports the arm is a fault, and `tetherplan sim`
writes a report, a GIF and an MP4 that show the motion."""

import json

import numpy as np
import pytest

from tetherplan.cli.main import main
from tetherplan.io.result import write_result
from tetherplan.sim import SimSettings, simulate, simulate_result, without_timing
from tetherplan.sim.guide import CLEARANCE, ROD_RADIUS

from conftest import SMALL_TASK


@pytest.fixture(scope="module")
def small_plan(planned, tmp_path_factory):
    """O+C on the small task, cut after the first hundred states with the
    slider in hand (the whole plan replays too; a test need not wait for it)."""
    folder = tmp_path_factory.mktemp("sim")
    task = folder / "small.yaml"
    task.write_text(SMALL_TASK)
    result = planned(task, "omms+cmms")
    assert result["summary"]["success"], result["summary"]["failure_reason"]
    first_held = next(i for i, s in enumerate(result["states"]) if s["slider_arm"] and s["holding_arm"])
    short = json.loads(json.dumps(result))
    short["states"] = short["states"][:first_held + 100]
    return short


def test_the_cable_stays_at_t_and_in_the_bore_and_the_simulation_is_stable(small_plan):
    report = simulate(small_plan)
    assert report["ok"], report["fault"]
    rows = report["states"]
    assert len(rows) == len(small_plan["states"]) == report["totals"]["states_simulated"]
    # Attached at T: the simulated cable starts at the tool's tail point.
    assert max(r["tail_gap_m"] for r in rows) < 0.005
    # Through the slider while a hand holds it: the simulated cable passes
    # the bore's centre within the ring's opening (11 mm clearance, pressed
    # a little into its 8 mm lip at a bend).
    held = [r for r in rows if r["slider"] == "held"]
    assert len(held) > 50
    assert max(r["bore_gap_m"] for r in held) < CLEARANCE + ROD_RADIUS
    # Stable: no link anywhere near the speed of an exploding chain (the arms move at 0.4 rad/s).
    assert max(r["max_link_speed"] for r in rows) < 1.0
    # The balancer holds the cable at B: its pin is never dragged off it.
    assert report["totals"]["max_outlet_gap_m"] < 0.02
    # The simulated cable follows the plan's straight segments while the slider holds it.
    assert report["totals"]["max_deviation_while_held_m"] < 0.03
    # Every row has the report's per-state fields, finite.
    for r in rows:
        assert isinstance(r["contacts"], list)
        assert np.isfinite([r["sim_bending"], r["planned_bending"], r["deviation_m"]]).all()
    assert report["totals"]["simulated_seconds"] == pytest.approx(1.0 + 0.05 * (len(rows) - 1), abs=0.01)


def test_same_result_same_report(small_plan):
    cut = json.loads(json.dumps(small_plan))
    cut["states"] = cut["states"][:120]
    a, b = simulate(cut), simulate(cut)
    assert json.dumps(without_timing(a)) == json.dumps(without_timing(b))


def test_a_state_that_teleports_the_arm_is_reported_not_simulated(small_plan):
    bad = json.loads(json.dumps(small_plan))
    k = 40
    for s in bad["states"][k:]:
        s["q_right"][1] += 0.5
    report = simulate(bad)
    assert not report["ok"]
    assert f"states {k - 1}-{k}" in report["fault"] and "jumps" in report["fault"]
    assert report["totals"]["states_simulated"] == k


def test_bad_settings_are_named():
    with pytest.raises(ValueError, match="state_duration"):
        SimSettings(state_duration=-1.0).validate()


def test_cli_writes_the_report_a_gif_and_an_mp4(small_plan, tmp_path, capsys):
    from PIL import Image

    cut = json.loads(json.dumps(small_plan))
    cut["states"] = cut["states"][:90]
    result = write_result(cut, tmp_path / "result.json")
    gif, mp4, report_path = tmp_path / "out.gif", tmp_path / "out.mp4", tmp_path / "report.json"
    code = main(["sim", str(result), "--gif", str(gif), "--mp4", str(mp4), "--report", str(report_path), "--quiet"])
    assert code == 0, capsys.readouterr().err
    report = json.loads(report_path.read_text())
    assert report["format"] == "tetherplan.sim/1"
    assert {"states", "max_deviation_m", "totals", "fault", "settings"} <= set(report)
    assert all({"contacts", "sim_bending"} <= set(r) for r in report["states"])
    assert report["timing"]["frames"] == 90 and report["timing"]["render_seconds_per_frame"] > 0
    image = Image.open(gif)
    assert image.n_frames == 90 and gif.stat().st_size < 10e6
    image.seek(0)
    first = np.asarray(image.convert("RGB"), dtype=float)
    image.seek(image.n_frames - 1)
    last = np.asarray(image.convert("RGB"), dtype=float)
    assert first.std() > 5            # a scene, not a blank frame
    assert np.abs(first - last).mean() > 0.5   # the arms have moved
    assert mp4.stat().st_size > 1000
    assert "cable contacts" in capsys.readouterr().out


def test_cli_refuses_a_failed_plan(tmp_path, capsys):
    failed = {"format": "tetherplan.result/1", "summary": {"success": False, "failure_reason": "no IK"},
              "states": []}
    path = tmp_path / "failed.json"
    path.write_text(json.dumps(failed))
    assert main(["sim", str(path), "--quiet"]) == 1
    assert "nothing to replay" in capsys.readouterr().err


def test_report_written_by_the_api(small_plan, tmp_path):
    cut = json.loads(json.dumps(small_plan))
    cut["states"] = cut["states"][:30]
    report = simulate_result(cut, report=tmp_path / "r.json")
    assert json.loads((tmp_path / "r.json").read_text())["totals"] == report["totals"]


def test_fixed_end_replay_says_whether_the_cable_touched_the_box(planned, tmp_path):
    """The balancer-less case: the whole cable is laid out (not the
    plan's shorter modelled polyline), lies on the table, and every contact
    with the box is in the report."""
    from test_planners import BOX, BOX_SIZE, FIXED_END

    task = tmp_path / "box.yaml"
    task.write_text(FIXED_END + f"obstacles:\n  - {{name: box, type: box, center: {BOX}, size: {BOX_SIZE}}}\n")
    result = planned(task, "omms+cmms")
    assert result["summary"]["success"], result["summary"]["failure_reason"]
    first_held = next(i for i, s in enumerate(result["states"]) if s["slider_arm"] and s["holding_arm"])
    result["states"] = result["states"][:first_held + 60]
    report = simulate(result)
    assert report["ok"], report["fault"]
    assert report["cable_mode"] == "fixed"
    rows = report["states"]
    assert report["totals"]["states_touching_table"] == sum(r["touches_table"] for r in rows) > 0
    touched = sum("box" in r["contacts"] for r in rows)
    assert report["totals"]["contacts"].get("box", 0) == touched
    assert max(r["tail_gap_m"] for r in rows) < 0.005
    assert max(r["max_link_speed"] for r in rows) < 3.0   # no faster than a falling cable
    # The simulated cable is the task's whole length (its joints do not stretch).
    assert abs(max(r["cable_out_m"] for r in rows) - result["cable"]["length"]) < 0.02
