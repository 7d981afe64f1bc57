"""The rope model's Python side (cable.rope): the slider's mode per state,
the obstacles it is given, and a plan's states carried from the replay's
layout at the start."""

from types import SimpleNamespace

import numpy as np

from tetherplan.cable import rope
from tetherplan.cable.laid import lying_height, resting_cable
from tetherplan.verify.bullet_world import TABLE_TOP

ANCHOR = np.array([0.79, -0.45, 0.907])


def _pose(position):
    pose = np.eye(4)
    pose[:3, 3] = position
    return pose


def test_the_slider_is_in_its_bore_until_a_hand_that_took_it_lets_go():
    rest, held = _pose([0.45, 0.0, 1.45]), _pose([0.40, 0.0, 1.40])
    states = [{"slider_pose": rest, "slider_arm": None}, {"slider_pose": rest, "slider_arm": "left"},
              {"slider_pose": held, "slider_arm": "left"}, {"slider_pose": held, "slider_arm": None},
              {"slider_pose": None, "slider_arm": None}]
    poses, modes = rope.slider_modes(states)
    assert modes.tolist() == [rope.BORE, rope.BORE, rope.BORE, rope.CLAMPED, rope.NONE]
    assert np.allclose(poses[2], held) and np.allclose(poses[4], np.eye(4))


def test_the_obstacles_are_the_table_then_the_tasks_boxes_turned_by_their_yaw():
    poses, halves = rope.boxes([{"name": "box", "type": "box", "center": [0.5, -0.2, 0.93], "size": [0.1, 0.06, 0.05],
                                 "yaw": np.pi / 2},
                                {"name": "post", "type": "cylinder", "center": [0.3, 0.2, 1.0], "radius": 0.02,
                                 "length": 0.2}])
    assert len(poses) == 2 and np.isclose(poses[0][2, 3] + halves[0][2], TABLE_TOP)
    assert np.allclose(halves[1], [0.05, 0.03, 0.025])
    assert np.allclose(poses[1][:3, 0], [0.0, 1.0, 0.0], atol=1e-12)   # x turned onto y


def test_a_still_plan_keeps_the_cable_threaded_on_the_table_and_through_s():
    """The resting slider and a still tool for 4 s: the rope settles from
    the replay's layout (a catenary resting on the table), keeps its length,
    stays threaded through the bore and on or above the table; the plan's
    cable is the rope with S put on it."""
    from tetherplan.sim.guide import CLEARANCE
    from tetherplan.sim.measure import point_to_polyline

    tail, slider = np.array([0.45, 0.0, 1.30]), _pose([0.45, 0.0, 1.45])
    first = np.array([tail, slider[:3, 3], ANCHOR])
    poses, modes = np.repeat(slider[None], 80, axis=0), np.full(80, rope.BORE, np.int32)
    cables, clamped = rope.carry(first, np.repeat(tail[None], 80, axis=0), poses, modes, 1.1, ANCHOR, 0.004, 0.05)
    floor = lying_height(TABLE_TOP, 0.004)
    layout = resting_cable(first, slider, 1.1, ANCHOR, floor)
    assert np.allclose(cables[:, 0], tail) and np.allclose(cables[:, -1], ANCHOR) and (clamped == -1).all()
    lengths = np.linalg.norm(np.diff(cables, axis=1), axis=2).sum(axis=1)
    assert np.all(np.abs(lengths - lengths[0]) < 1e-5) and abs(lengths[0] - 1.1) < 0.01
    # Settled: what still swings after the replay's second of settling dies
    # out (under half a millimetre a state over the last second).
    assert np.abs(np.diff(cables[-20:], axis=0)).max() < 5e-4
    assert point_to_polyline(slider[:3, 3][None], cables[-1])[0] < CLEARANCE + 1e-3
    assert point_to_polyline(cables[-1][-5:], layout).max() < 2e-3     # resting where laid near F
    assert cables[:, :, 2].min() >= floor - 1e-3

    states = [SimpleNamespace(slider_pose=slider, slider_arm=None, slider=slider[:3, 3], cable=first)
              for _ in range(3)]
    cell = SimpleNamespace(cable_length=1.1, anchor=ANCHOR, cable_radius=0.004, slider=SimpleNamespace(mass=0.05))
    rope.rope_states(cell, states, [])
    for s in states:
        assert (np.linalg.norm(s.cable - slider[:3, 3], axis=1) < 1e-12).any()
        length = np.linalg.norm(np.diff(s.cable, axis=0), axis=1).sum()
        assert length <= 1.1 + rope.length_allowance("rope")


def test_o_plus_c_carries_the_rope_through_its_plan_and_the_checker_agrees(planned, tmp_path):
    """Benchmark 4's goals with the fixed-end defaults and `slack_model:
    rope`: O+C plans it (each state with the catenary, then the rope carried
    through the whole plan and judged); every state's cable is the rope,
    from T through S to F, within the length the detour through S allows,
    and the independent checker passes the result."""
    import yaml

    from tetherplan.paper import task_path
    from tetherplan.verify.check import check_result

    path = task_path(4)
    body = yaml.safe_load(path.read_text())
    body["cable"] = {"mode": "fixed", "slack_model": "rope"}
    # A budget no loaded machine reaches: the plan is the task's, not the clock's.
    body["planner"] = {**(body.get("planner") or {}), "time_budget": 600}
    if "goal_set" in body:
        body["goal_set"] = str((path.parent / body["goal_set"]).resolve())
    task = tmp_path / "bench4-rope.yaml"
    task.write_text(yaml.safe_dump(body, sort_keys=False))
    result = planned(task, "omms+cmms")
    assert result["summary"]["success"], result["summary"]["failure_reason"]
    assert result["cable"]["slack_model"] == "rope"
    limit = result["cable"]["length"] + rope.length_allowance("rope") + 1e-9
    for s in result["states"]:
        cable = np.asarray(s["cable"], float)
        assert len(cable) > 50                                   # a rope's points, not a per-state model's
        assert np.linalg.norm(np.diff(cable, axis=0), axis=1).sum() <= limit
        if s["slider"] is not None:
            assert (np.linalg.norm(cable - np.asarray(s["slider"]), axis=1) < 1e-9).any()
    assert result["summary"]["max_acc_deg"] <= 30.0 + 1e-6
    report = check_result(result)
    assert report.ok, report.problems[:5]
