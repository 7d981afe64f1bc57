"""The O+C release: the cable as it lies is an obstacle the leaving arm is
planned around; a plan whose modelled cable touches the robot is no O+C
success (the failure names the state and the link); `tetherplan bench sim`
replays the benchmarks and counts the states in which the simulated cable
touches the robot."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

import tetherplan as tp
from tetherplan.cli.main import main
from tetherplan.analysis import replay_summary
from tetherplan.paper import replays, task_path
from tetherplan.planners.cell import build_cell
from tetherplan.planners.cmms.laid_cable import arm_links, cable_as_obstacle
from tetherplan.planners.invariants import cable_robot_contacts
from tetherplan.planners.omms import plan_motion
from tetherplan.planners.types import StageClock

from conftest import SMALL_TASK


@pytest.fixture(scope="module")
def cell_and_task(tmp_path_factory):
    path = tmp_path_factory.mktemp("release") / "task.yaml"
    path.write_text(SMALL_TASK)
    task = tp.load_task(path)
    return build_cell(task), task


def _cable_contacts(cell, q_left, q_right, cable):
    scene = cell.scene
    n = len(q_left)
    scene.set_cable(radius=cell.cable_radius)
    _, pairs = scene.check_states({"left": q_left, "right": np.repeat(q_right[None], n, axis=0)},
                                  np.repeat(cable[None], n, axis=0))
    left = set(arm_links(cell.robot, "left"))
    return [i for i, ps in enumerate(pairs) if any("cable" in p and (set(p) & left) for p in ps)]


def test_the_leaving_arm_is_planned_around_the_laid_cable(cell_and_task):
    """A cable laid across the left arm's straight way home -> goal: the
    straight motion runs into it, the motion planned with the cable as an
    obstacle does not touch it in any state."""
    cell, task = cell_and_task
    robot = cell.robot
    home, right = robot.home("left"), robot.home("right")
    goal = home + np.array([0.6, -0.2, 0.4, 0.0, 0.3, 0.0])
    straight = np.linspace(home, goal, 60)
    mid = robot.fk("left", straight[30])[:3, 3]
    cable = np.array([mid + [0.0, 0.0, -0.2], mid, mid + [0.0, 0.0, 0.25]])
    assert _cable_contacts(cell, straight, right, cable), "the test cable must lie across the straight motion"
    far = np.eye(4)
    far[:3, 3] = cable[-1]   # the slider at the cable's far end, away from the motion
    with cable_as_obstacle(cell, cable, "left", far):
        path = plan_motion(cell, "left", home, goal, right, 3, task, StageClock())
    assert np.abs(path[-1] - goal).max() < 1e-9
    assert not _cable_contacts(cell, np.asarray(path), right, cable)
    assert "laid_cable" not in cell.scene.objects


def test_a_cable_on_the_robot_is_named_by_state_and_link():
    robot = SimpleNamespace(link_names=["RARM_JOINT4_Link", "RARM_JOINT5_Link", "CHEST_JOINT0_Link"])
    cell = SimpleNamespace(robot=robot)
    states = [SimpleNamespace(cable_contacts=[], phase="transfer"),
              SimpleNamespace(cable_contacts=[["box", "cable"]], phase="transfer"),
              SimpleNamespace(cable_contacts=[["RARM_JOINT4_Link", "cable"]], phase="release"),
              SimpleNamespace(cable_contacts=[["RARM_JOINT5_Link", "cable"], ["RARM_JOINT4_Link", "cable"]],
                              phase="release")]
    message = cable_robot_contacts(cell, states)
    assert "2 of 4 states" in message and "first at state 2 (release: RARM_JOINT4_Link;" in message
    assert "in all: RARM_JOINT4_Link, RARM_JOINT5_Link" in message
    assert cable_robot_contacts(cell, states[:2]) == ""   # an obstacle is not the robot


def test_robot_contact_states_counts_links_only():
    result = {"robot": {"name": "nextage"},
              "states": [{"phase": p} for p in ("transfer", "transfer", "release", "release")]}
    report = {"states": [{"index": 0, "contacts": ["table"]}, {"index": 1, "contacts": ["RARM_JOINT5_Link"]},
                         {"index": 2, "contacts": ["tool", "RARM_JOINT5_Link", "RARM_JOINT4_Link"]},
                         {"index": 3, "contacts": []}]}
    out = replay_summary.robot_contact_states(result, report)
    assert out == {"cable_contact_states": 2, "release_cable_contact_states": 1, "first_cable_contact_state": 1,
                   "cable_contact_links": {"RARM_JOINT4_Link": 1, "RARM_JOINT5_Link": 2}}


def test_held_turns_name_the_fold_tilt_and_bend_where_the_replay_strays_most():
    # T at the origin; S 0.1 m below it; the balancer straight above: a
    # cable folded back 180 deg at S, the slider's hole upright (along the
    # cable, the wrong way round, which is the same hole). Then S 0.1 m
    # beside T: a right angle and the lean of S -> B off the vertical,
    # atan(0.1 / 1), the hole tilted 40 deg off the vertical about y.
    def state(slider, bending, hole_tilt_deg):
        pose = np.eye(4)
        a = np.radians(hole_tilt_deg)
        pose[:3, :3] = [[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]]
        pose[:3, 3] = slider
        return {"slider": slider, "bending": bending, "cable": [[0, 0, 0], slider, [0, 0, 1.0]],
                "slider_pose": pose.tolist()}
    result = {"states": [state([0, 0, -0.1], 0.0, 180.0), state([0.1, 0, 0], np.radians(30), 40.0),
                         state([0.1, 0, 0], 0.2, 90.0)]}
    report = {"states": [{"index": 0, "slider": "held", "deviation_m": 0.01},
                         {"index": 1, "slider": "held", "deviation_m": 0.04},
                         {"index": 2, "slider": "released", "deviation_m": 0.09}]}
    out = replay_summary.held_turns(result, report)
    lean = np.degrees(np.arctan(0.1))  # S -> B leans towards -x, the hole towards +x
    assert out == {"max_fold_held_deg": 180.0, "max_bend_held_deg": 30.0, "max_tilt_held_deg": round(40.0 + lean, 1),
                   "worst_held_state": 1, "fold_at_worst_held_deg": round(90.0 + lean, 1),
                   "bend_at_worst_held_deg": 30.0, "tilt_at_worst_held_deg": round(40.0 + lean, 1)}
    assert replay_summary.held_turns(result, {"states": report["states"][2:]})["worst_held_state"] is None


def test_bench_sim_quick_writes_the_table(planned, tmp_path, monkeypatch, capsys):
    """`bench sim --quick`: benchmark 4's O+C and O plans (the session's
    cached plans) replayed for their first states; sim.json's rows and
    sim.md."""
    monkeypatch.setattr(replays, "plan_task", lambda path, planner, quiet=True: planned(path, planner))
    monkeypatch.setattr(replays, "QUICK_REPLAY_STATES", 60)
    assert main(["bench", "sim", "--quick", "--out", str(tmp_path), "--quiet"]) == 0
    data = json.loads((tmp_path / "sim.json").read_text())
    assert data["quick"] and data["replay_states"] == 60
    rows = data["rows"]
    assert [(r["bench"], r["planner"]) for r in rows] == [(4, "omms+cmms"), (4, "omms")]
    for r, planner in zip(rows, ("omms+cmms", "omms")):
        result = planned(task_path(4), planner)
        assert r["planned"] and r["states"] == len(result["states"]) and r["states_simulated"] == 60
        assert not r["replayed_whole"]           # 60 of its states only
        assert {"max_deviation_held_m", "max_deviation_m", "cable_contact_states", "release_cable_contact_states",
                "model_cable_contact_states", "cable_contact_links", "max_fold_held_deg",
                "fold_at_worst_held_deg", "bend_at_worst_held_deg", "tilt_at_worst_held_deg"} <= set(r)
        assert r["model_cable_contact_states"] == replay_summary.model_contact_states(result)
    table = (tmp_path / "sim.md").read_text()
    assert "| 4 | O+C |" in table and "| 4 | O |" in table
    assert "sim.json" in capsys.readouterr().out


def test_clamp_positions_turn_stretch_and_raise_the_held_one():
    from tetherplan.planners.cmms.clamp import CLAMP_LIFTS, CLAMP_STRETCH, CLAMP_TURNS, clamp_positions

    tail, held = np.array([0.4, -0.1, 1.1]), np.array([0.5, -0.05, 1.15])
    r = np.linalg.norm(held - tail)
    out = np.array(clamp_positions(tail, held))
    assert len(out) == len(CLAMP_LIFTS) * len(CLAMP_STRETCH) * (1 + 4 * (len(CLAMP_TURNS) - 1)) - 1
    assert np.linalg.norm(out - held, axis=1).min() > 1e-6          # the held place itself is not a candidate
    assert len(np.unique(out.round(9), axis=0)) == len(out)
    unraised = out[:len(CLAMP_STRETCH) * (1 + 4 * (len(CLAMP_TURNS) - 1)) - 1]
    d = unraised - tail
    lengths = np.linalg.norm(d, axis=1)
    assert set(np.round(lengths / r, 9)) == set(np.round(CLAMP_STRETCH, 9))
    turns = np.arccos(np.clip(d @ (held - tail) / (lengths * r), -1, 1))
    assert set(np.round(turns, 6)) == set(np.round(CLAMP_TURNS, 6))
    # The least changed first: the unturned, unraised stretches lead.
    np.testing.assert_allclose(out[0], tail + CLAMP_STRETCH[1] * (held - tail))


def test_a_random_task_trial_reports_its_replay(planned, monkeypatch):
    """benchmarks/random_tasks.py --replay: a planned trial carries its
    modelled contacts and its replay's contact share and deviation (the
    session's cached benchmark 4 plan, replayed for its first states)."""
    from tetherplan.analysis import random_tasks

    result = planned(task_path(4), "omms+cmms")
    monkeypatch.setattr(random_tasks, "plan_task", lambda task, planner: result)
    monkeypatch.setattr(random_tasks, "replay_summary", lambda r: replay_summary.replay_summary(r, 40))
    row = random_tasks.plan_and_check(tp.load_task(task_path(4)).to_dict(), "bench4", "omms+cmms", replay=True)
    assert row["success"] and row["check_ok"]
    assert row["model_cable_contact_states"] == replay_summary.model_contact_states(result) == 0
    replay = row["replay"]
    assert set(replay) == set(random_tasks.REPLAY_KEYS)
    assert not replay["replayed_whole"]      # 40 of its states only
    assert replay["cable_contact_share"] == round(replay["cable_contact_states"] / 40, 4)
    assert replay["max_deviation_held_m"] is None    # its first 40 states approach the tool: no slider held yet
    assert "replay" not in random_tasks.plan_and_check(tp.load_task(task_path(4)).to_dict(), "bench4", "omms+cmms")


def test_the_ways_off_a_sliding_slider_lead_away_from_its_slide():
    """The let-go slider slides onto T -> B while the hand backs off: the
    ways that move the hand against the slide are tried first, the ones
    along it last; with no slide the approach's own line comes first."""
    from tetherplan.planners.cmms.release import RETREAT_ANGLES, _retreats_away_from, retreat

    rng = np.random.default_rng(3)
    for _ in range(5):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        tcp = np.eye(4)
        tcp[:3, :3] = q * np.sign(np.linalg.det(q))
        tcp[:3, 3] = rng.uniform(-0.5, 0.5, 3)
        slide = rng.normal(size=3)
        slide *= 0.1 / np.linalg.norm(slide)
        ways = _retreats_away_from(tcp, slide)
        assert sorted(n for n, _ in ways) == list(range(3 * len(RETREAT_ANGLES)))
        along = [float((retreat(tcp, 1.0, sideways)[:3, 3] - tcp[:3, 3]) @ slide) for _, (sideways, _f) in ways]
        assert along[0] == pytest.approx(min(along), abs=0.01)
        assert along[-1] == pytest.approx(max(along), abs=0.01)
        assert along[0] < along[-1]
        unordered = _retreats_away_from(tcp, slide * 0.05)
        assert [n for n, _ in unordered] == list(range(3 * len(RETREAT_ANGLES)))


def test_a_slider_far_from_its_straight_line_is_guided_most_of_the_way():
    """With a balancer the hand carries a slider held far from T -> B most
    of the way there before letting go, the nearest place first; one held
    near the line is let go where it is."""
    from tetherplan.planners.cmms.clamp import GUIDED_SLIDE, guided_positions

    held, released = np.array([0.57, 0.15, 1.13]), np.array([0.50, 0.05, 1.20])
    out = guided_positions(held, released)
    left = [np.linalg.norm(released - p) for p in out]
    assert len(out) >= 2 and all(x <= np.linalg.norm(released - held) for x in left)
    assert left[0] <= left[1] <= GUIDED_SLIDE + 1e-12 and left == sorted(left)
    for p in out:   # on the way from the held place to T -> B
        np.testing.assert_allclose(np.cross(p - held, released - held), 0.0, atol=1e-12)
    assert guided_positions(held, held + [0.0, 0.0, 0.8 * GUIDED_SLIDE]) == []


def test_a_let_go_slider_swings_on_its_arc_about_the_tail(cell_and_task):
    """Let go, the slider keeps its length of cable from T (the balancer
    keeps it taut), so it swings about T onto T -> B, in steps of at most 5
    degrees, and ends on that line: a chord from the held place would pass
    the tail at half the distance on a 120-degree swing, into the tool."""
    from tetherplan.geometry.transforms import frame_along
    from tetherplan.planners.cmms.release import straightening

    cell, task = cell_and_task
    pose = task.initial_tool_pose
    tail = cell.tail_world(pose)
    up = (cell.anchor - tail) / np.linalg.norm(cell.anchor - tail)
    side = np.cross(up, [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    held = tail + 0.12 * (np.cos(np.radians(120)) * up + np.sin(np.radians(120)) * side)
    poses = straightening(cell, pose, frame_along(held, up))
    points = np.array([p[:3, 3] for p in poses])
    np.testing.assert_allclose(np.linalg.norm(points - tail, axis=1), 0.12, atol=1e-9)
    np.testing.assert_allclose(points[-1], tail + 0.12 * up, atol=1e-9)
    directions = np.vstack([held, points]) - tail
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    steps = np.degrees(np.arccos(np.clip(np.sum(directions[1:] * directions[:-1], axis=1), -1, 1)))
    assert steps.max() <= 5.0 + 1e-9 and len(poses) >= 24


def test_where_no_release_leaves_the_cable_clear_the_cable_arm_keeps_the_slider(cell_and_task, monkeypatch):
    """Every release refused (as where each way off the let-go slider meets
    the robot): O+C still plans, the cable arm keeping the slider at the
    end, the summary saying so, and the result passes the checker; with the
    releases allowed the same task ends released."""
    import tetherplan.planners.cmms.planner as cmms_planner
    from tetherplan.errors import PlanningError
    from tetherplan.planners.registry import plan_task
    from tetherplan.verify.check import check_result

    _, task = cell_and_task
    released = plan_task(task, "omms+cmms")["summary"]
    assert released["success"] and not released["slider_held_at_end"]

    def refused(*args, **kwargs):
        raise PlanningError("no way off the released slider (refused for the test)")

    monkeypatch.setattr(cmms_planner, "plan_release", refused)
    result = plan_task(task, "omms+cmms")
    summary = result["summary"]
    assert summary["success"], summary["failure_reason"]
    assert summary["slider_held_at_end"] and summary["counts"]["slider_held_at_the_end"] == 1
    assert summary["max_acc_deg"] <= 30.0
    report = check_result(result)
    assert report.ok, report.problems[:3]
