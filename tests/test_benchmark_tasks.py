"""The paper's six benchmark tasks plan with both baseline planners and with
O+C, and every result passes the independent checker; O+C keeps A_cc within
the threshold and, on average, at least halves O's maximum (the paper's
claim)."""


import numpy as np
import pytest

from tetherplan.verify.check import check_result

from tetherplan.analysis import replay_summary
from tetherplan.cable.at_slider import slider_folds, slider_tilts
from tetherplan.planners.cell import BALANCER_SLIDER_BOUNDS
from tetherplan.paper import TASKS
MAX_ACC = {}  # (planner, bench) -> max A_cc in degrees, filled by the tests below


@pytest.mark.parametrize("planner", ["omms", "handover", "omms+cmms"])
@pytest.mark.parametrize("number", range(1, 7))
def test_benchmark_plans_and_checks(planned, number, planner):
    result = planned(TASKS / f"bench{number}.yaml", planner)
    summary = result["summary"]
    assert summary["success"], summary["failure_reason"]
    report = check_result(result)
    assert report.ok, report.problems[:5]
    assert report.checked["acc_states"] > 0
    goals = [s for s in result["task"]["goals"]]
    assert len(goals) == 3
    MAX_ACC[planner, number] = summary["max_acc_deg"]
    if planner == "omms+cmms":
        assert summary["max_acc_deg_before_release"] <= 30.0
        # While the slider is held the modelled cable touches nothing
        # outside the ignore zones (the tool's tail, the fingers on the slider).
        held = [s for s in result["states"] if s["slider_arm"] is not None]
        assert held and not any(s["cable_contacts"] for s in held)
        # In no state, the release included, does the modelled cable touch the robot.
        assert replay_summary.model_contact_states(result) == 0
        # Along the goals the held cable keeps within the loosest bounds at
        # the slider (the balancer's simulated cable strays beyond them).
        moving = [s for s in held if s["phase"] == "transfer" and s["slider"] is not None]
        cables = np.array([np.asarray(s["cable"], float)[:3] for s in moving])
        fold, tilt = BALANCER_SLIDER_BOUNDS[-1]
        assert np.degrees(slider_folds(cables).max()) <= np.degrees(fold) + 0.01
        assert np.degrees(slider_tilts([s["slider_pose"] for s in moving], cables).max()) <= np.degrees(tilt) + 0.01


def test_cmms_at_least_halves_omms_maximum_on_average():
    pairs = [(MAX_ACC.get(("omms", n)), MAX_ACC.get(("omms+cmms", n))) for n in range(1, 7)]
    if any(o is None or c is None for o, c in pairs):
        pytest.skip("needs the O and O+C benchmark plans of this session (run the whole module)")
    reductions = [1.0 - c / o if o > 0 else 0.0 for o, c in pairs]
    assert np.mean(reductions) >= 0.5, reductions
