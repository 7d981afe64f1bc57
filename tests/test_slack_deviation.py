"""The slack-cable deviation measure (analysis.slack_deviation) on cables
whose distances are known by hand."""

import numpy as np
import pytest

from tetherplan.analysis import slack_deviation as sd

RADIUS = 0.004
FLOOR = sd.TABLE_TOP + RADIUS   # a cable lying on the table has its centre here


def _cable(lifted_end, lying_end):
    """T above S, a straight drop from S to the table, then a straight run on it."""
    s = np.array([0.4, 0.0, 1.2])
    return np.array([[0.4, 0.0, 1.35], s, [lifted_end, 0.0, FLOOR], [lying_end, 0.0, FLOOR]]), s


def test_a_cable_against_itself_deviates_nowhere():
    cable, s = _cable(0.5, 0.8)
    out = sd.state_deviation(cable, cable, s, RADIUS)
    assert out["lifted_m"] == pytest.approx(0.0, abs=1e-12) and out["lying_m"] == pytest.approx(0.0, abs=1e-12)
    assert 0.0 < out["sim_lying_share"] == out["plan_lying_share"] < 1.0


def test_a_cable_laid_aside_deviates_in_its_lying_part_by_the_offset():
    planned, s = _cable(0.5, 0.8)
    simulated = planned.copy()
    simulated[3, 1] = 0.03          # the far end of the lying run 3 cm aside
    out = sd.state_deviation(simulated, planned, s, RADIUS)
    assert out["lying_m"] == pytest.approx(0.03, abs=1e-6)
    # The lifted drop is the same in both; near where it touches down the
    # lying run has barely moved.
    assert out["lifted_m"] == pytest.approx(0.0, abs=1e-9)


def test_a_cable_hanging_further_out_deviates_in_both_parts_by_hand_computed_distances():
    planned, s = _cable(0.5, 0.8)
    simulated, _ = _cable(0.55, 0.8)   # touches down 5 cm further out
    out = sd.state_deviation(simulated, planned, s, RADIUS)
    # In the x-z plane: the simulated drop runs from S (0.4, 1.2) to its
    # foot (0.55, FLOOR). The planned cable lies on the table from 0.5 on,
    # so its point (0.5, FLOOR) is the lying part's farthest from the
    # simulated cable: its distance to the simulated drop's line.
    drop = np.array([0.15, FLOOR - 1.2])
    normal = np.array([-drop[1], drop[0]]) / np.linalg.norm(drop)
    assert out["lying_m"] == pytest.approx(abs(np.array([0.1, FLOOR - 1.2]) @ normal), abs=1e-3)
    # The simulated drop's lowest lifted points, just above the lying band
    # near x = 0.55, are farthest from the planned drop and about the band
    # above the planned lying run: a lifted deviation between the two.
    assert sd.LYING_BAND < out["lifted_m"] < out["lying_m"] + 1e-3


def test_only_the_cable_beyond_the_slider_counts():
    planned, s = _cable(0.5, 0.8)
    simulated = planned.copy()
    simulated[0] = [0.5, 0.0, 1.35]      # T -> S strays 10 cm: not the slack cable's business
    out = sd.state_deviation(simulated, planned, s, RADIUS)
    assert out["lifted_m"] == pytest.approx(0.0, abs=1e-9)


def test_a_balancer_result_is_refused_and_summaries_count_states_over_the_bounds():
    with pytest.raises(ValueError, match="balancer"):
        sd.deviations({"cable": {"mode": "balancer"}, "states": []}, [])
    rows = [{"lifted_m": 0.01, "lying_m": 0.06}, {"lifted_m": 0.04, "lying_m": 0.02}, {"lifted_m": 0.02, "lying_m": 0.0}]
    out = sd.summarise(rows)
    assert out["states_measured"] == 3 and out["max_lifted_m"] == 0.04 and out["median_lying_m"] == 0.02
    assert out["lifted_over_bound_states"] == 1 and out["lying_over_bound_states"] == 1


def test_the_carried_models_follow_the_simulated_cable_closer_than_the_per_state_models(planned, tmp_path):
    """Table II's first trial, O+C, its first 300 states replayed (the
    slider taken, the tool picked, the first stretch carried): on the same
    motion the laid cable strays less from the simulated one than the
    catenary of each state, and that less than the straight line; the rope
    stays within the bounds the slack model is held to in every state."""
    from tetherplan.paper.table2 import boxes_near_the_line, task_text

    task = tmp_path / "trial01.yaml"
    task.write_text(task_text(1, boxes_near_the_line(1)[0]))
    result = planned(task, "omms+cmms")
    assert result["summary"]["success"], result["summary"]["failure_reason"]
    report, frames = sd.replay_frames(result, 300)
    assert report["ok"] and len(frames) == 300, report["fault"]
    out = {model: sd.summarise(sd.deviations(result, frames, model))
           for model in ("plan", "catenary", "laid", "rope")}
    assert out["laid"]["states_measured"] == 300
    for part in ("lifted", "lying"):
        assert out["laid"][f"median_{part}_m"] < out["catenary"][f"median_{part}_m"] < out["plan"][f"median_{part}_m"]
    # Laid, the lying part is within its bound in most states; the plan's
    # own straight line is off by decimetres.
    assert out["laid"]["median_lying_m"] <= sd.LYING_BOUND_M < out["plan"]["median_lying_m"]
    # The rope (carried through the same motion as the simulated cable is)
    # within both bounds throughout, and nearer than the laid cable.
    assert out["rope"]["states_measured"] == 300
    assert out["rope"]["max_lifted_m"] <= sd.LIFTED_BOUND_M and out["rope"]["max_lying_m"] <= sd.LYING_BOUND_M
    for part in ("lifted", "lying"):
        assert out["rope"][f"median_{part}_m"] < out["laid"][f"median_{part}_m"]


def test_lay_states_lays_every_state_with_the_slider_on_the_cable_from_the_resting_layout():
    from types import SimpleNamespace

    from tetherplan.cable.laid import lay_states, resting_cable

    floor = FLOOR + 1e-3
    anchor = np.array([0.79, -0.45, 0.907])
    cell = SimpleNamespace(cable_length=1.1, anchor=anchor, cable_shape=SimpleNamespace(floor_z=floor))

    def state(tail, slider):
        pose = np.eye(4)
        pose[:3, 3] = slider
        pose[:3, 2] = [0.0, 0.0, 1.0]   # the bore upright
        return SimpleNamespace(slider_pose=pose, cable=np.array([tail, slider, anchor]))

    states = [state([0.45, 0.0, 1.30], [0.45, 0.0, 1.45]), state([0.45, 0.0, 1.30], [0.40, -0.05, 1.40]),
              SimpleNamespace(slider_pose=None, cable=np.array([[0.4, 0.0, 1.2], anchor]))]
    lay_states(cell, states)
    for s in states[:2]:
        assert np.allclose(s.cable[0], [0.45, 0.0, 1.30]) and np.allclose(s.cable[1], s.slider_pose[:3, 3])
        assert np.allclose(s.cable[-1], anchor) and s.cable[:, 2].min() >= floor - 1e-9
        assert np.linalg.norm(np.diff(s.cable, axis=0), axis=1).sum() <= 1.1 + 1e-6
    assert len(states[2].cable) == 2                  # no slider on the cable: left as it was
    # At the start the laid cable lies where the replay lays it out (to
    # within what resampling it evenly takes off the rise to F, 5 mm above
    # the lying cable).
    start = resting_cable(np.array([[0.45, 0.0, 1.30], [0.45, 0.0, 1.45], anchor]), states[0].slider_pose, 1.1,
                          anchor, floor)
    lying = start[start[:, 2] <= floor + 1e-6]
    assert sd.point_to_polyline(lying, states[0].cable).max() < 3e-3
