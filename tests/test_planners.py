"""The OMMS and handover planners end to end: task file in, result file out,
re-validated by the independent checker."""

import json

import numpy as np
import tetherplan as tp
import pytest

from tetherplan.verify.check import check_result
from tetherplan.cli.main import main
from tetherplan.planners.registry import plan_task
from tetherplan.io.result import read_result, without_timing

from conftest import DOWN, SMALL_TASK

SMALL = SMALL_TASK


def _plan_only(result):
    """The result without timing and without the task file's path: `planned`
    may have planned the same task from another test's file."""
    out = without_timing(result)
    out["task"].pop("source", None)
    return out


def task_file(tmp_path, text, name="task.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture(autouse=True)
def grasp_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("TETHERPLAN_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


@pytest.mark.parametrize("planner", ["omms", "handover"])
def test_plan_passes_the_independent_check(planned, tmp_path, planner):
    result = planned(task_file(tmp_path, SMALL), planner)
    s = result["summary"]
    assert s["success"], s["failure_reason"]
    report = check_result(result)
    assert report.ok, report.problems
    assert report.checked["collision_states"] == len(result["states"])
    phases = [st["phase"] for st in result["states"]]
    assert phases[0] == "approach" and "grasp" in phases and phases[-1] == "transfer"
    # Held states carry a grasp, and the tool ends at the last goal.
    last = np.array(result["states"][-1]["tool_pose"])
    np.testing.assert_allclose(last[:3, 3], [0.45, -0.05, 1.20], atol=1e-4)
    assert s["max_acc_deg"] == pytest.approx(np.degrees(max(st["acc"] for st in result["states"])))


def test_same_task_and_seed_same_result(tmp_path):
    path = task_file(tmp_path, SMALL)
    a, b = plan_task(path, "omms"), plan_task(path, "omms")
    assert json.dumps(without_timing(a)) == json.dumps(without_timing(b))


def test_checker_catches_tampering(planned, tmp_path):
    result = planned(task_file(tmp_path, SMALL), "omms")
    bad = json.loads(json.dumps(result))
    held = next(i for i, s in enumerate(bad["states"]) if s["holding_arm"])
    bad["states"][held + 5]["q_right"][2] += 0.1          # a jump and a wrong tool pose
    bad["states"][-1]["acc"] += 0.2                        # a wrong A_cc
    report = check_result(bad)
    text = "\n".join(report.problems)
    assert "jumps" in text and "tool pose" in text and "acc recorded" in text


def test_handover_when_no_single_hand_reaches_every_goal(tmp_path):
    text = f"""format: tetherplan.task/1
name: swap
goals:
  - {{name: right_side, position: [0.38, -0.32, 1.05], rotation: {DOWN}}}
  - {{name: left_side, position: [0.38, 0.32, 1.05], rotation: {DOWN}}}
seed: 1
"""
    result = plan_task(task_file(tmp_path, text), "handover")
    assert result["summary"]["success"], result["summary"]["failure_reason"]
    assert result["summary"]["counts"]["handovers"] >= 1
    holders = [s["holding_arm"] for s in result["states"] if s["holding_arm"]]
    assert "right" in holders and "left" in holders
    assert any(s["both_hands"] for s in result["states"])
    report = check_result(result)
    assert report.ok, report.problems
    omms = plan_task(task_file(tmp_path, text), "omms")
    assert not omms["summary"]["success"]


def test_oc_says_at_once_when_the_slider_cannot_be_held_at_the_last_goal(tmp_path):
    """A last goal whose tail points away from the cable arm, out of its
    reach: no tool grasp can help, so O+C fails before planning any motion,
    naming the goal and why."""
    text = """format: tetherplan.task/1
name: tail_out_of_reach
goals:
  - {name: far_right, position: [0.40, -0.45, 1.10], rotation: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]}
seed: 0
"""
    summary = plan_task(task_file(tmp_path, text), "omms+cmms")["summary"]
    assert not summary["success"]
    reason = summary["failure_reason"]
    assert reason.startswith("at the last goal (far_right) the cable arm cannot hold the slider"), reason
    assert "no IK solution" in reason
    assert summary["counts"].get("rrt_queries", 0) == 0


def test_oc_holds_the_slider_on_a_steep_tilt_where_nothing_gentler_holds(tmp_path):
    """A last goal with the tail pointing down 5 cm above the table: the
    slider cannot go behind the tail (Eq. 5 is under the table top and the
    gentle tilts run into it), so the cable arm holds it off to the side, the
    cable bent steeply at the tail but away from the hand, A_cc within 30
    deg, and the independent checker agrees."""
    text = """format: tetherplan.task/1
name: tail_down_near_the_table
goals:
  - {name: low, position: [0.44, -0.10, 1.06], quaternion: [-0.44096, -0.62242, -0.32491, 0.55909]}
seed: 0
"""
    result = plan_task(task_file(tmp_path, text), "omms+cmms")
    summary = result["summary"]
    assert summary["success"], summary["failure_reason"]
    assert summary["counts"]["tool_grasps_held_at_the_last_goal_only_with_steep_tilts"] >= 1
    assert summary["max_acc_deg"] <= 30.0
    last_held = [s for s in result["states"] if s["slider_arm"] is not None][-1]
    assert np.degrees(last_held["bending"]) > 45.0
    report = check_result(result)
    assert report.ok, report.problems


def test_unreachable_goal_is_a_reported_failure(tmp_path, capsys):
    text = SMALL.replace("[0.45, -0.05, 1.20]", "[1.40, -0.05, 1.20]")
    out = tmp_path / "r.json"
    assert main(["plan", str(task_file(tmp_path, text)), "--planner", "omms", "-o", str(out), "--quiet"]) == 2
    result = read_result(out)
    assert not result["summary"]["success"] and result["states"] == []
    assert "goal forward" in result["summary"]["failure_reason"]
    assert "no plan" in capsys.readouterr().err
    assert main(["check", str(out)]) == 0   # a reported failure is a valid result file


def test_goal_inside_an_obstacle_is_a_reported_failure(tmp_path):
    text = SMALL + "obstacles:\n  - {name: crate, center: [0.45, -0.05, 1.20], size: [0.2, 0.2, 0.2]}\n"
    result = plan_task(task_file(tmp_path, text), "omms")
    assert not result["summary"]["success"]
    assert "collide" in result["summary"]["failure_reason"]


def test_malformed_task_and_unknown_planner(tmp_path, capsys):
    bad = task_file(tmp_path, SMALL.replace("[0.40, -0.10, 1.15]", "high"))
    assert main(["plan", str(bad), "-o", str(tmp_path / "r.json"), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "goals[0].position" in err and "Traceback" not in err
    with pytest.raises(SystemExit) as exit_info:
        main(["plan", str(bad), "--planner", "teleport", "-o", str(tmp_path / "r.json")])
    assert exit_info.value.code == 2
    assert "invalid choice: 'teleport'" in capsys.readouterr().err


def test_check_rejects_a_non_result(tmp_path, capsys):
    path = tmp_path / "x.json"
    path.write_text('{"format": "something/else"}')
    assert main(["check", str(path)]) == 1
    assert "format: expected 'tetherplan.result/1'" in capsys.readouterr().err


def test_cmms_plan_holds_the_cable_behind_the_tool(planned, tmp_path):
    path = task_file(tmp_path, SMALL)
    result = planned(path, "omms+cmms")
    s = result["summary"]
    assert s["success"], s["failure_reason"]
    report = check_result(result)
    assert report.ok, report.problems[:5]
    held = [st for st in result["states"] if st["slider_arm"] == "left"]
    assert held and all(np.asarray(st["cable"]).shape == (3, 3) for st in held)
    phases = [st["phase"] for st in result["states"]]
    assert phases[0] == "approach" and phases[-1] == "release"
    # While the slider is held the cable leaves the tail straight behind the
    # tool: no accumulation; O's bending comes back only once it is released.
    assert s["max_acc_deg_before_release"] <= 30.0
    omms = planned(path, "omms")
    assert s["max_acc_deg_before_release"] <= omms["summary"]["max_acc_deg"]
    again = plan_task(path, "omms+cmms")   # planned afresh: the same task and seed give the same plan
    assert json.dumps(_plan_only(result)) == json.dumps(_plan_only(again))
    # The checker places the slider too: one pushed into the table is caught.
    bad = json.loads(json.dumps(result))
    state = next(st for st in bad["states"] if st["slider_arm"] == "left")
    state["slider_pose"][2][3] = 0.88
    assert any("slider collides with table" in p for p in check_result(bad).problems)


FIXED_END = SMALL.replace("seed: 3", """seed: 3
cable: {mode: fixed, length: 0.95, anchor: [0.30, 0.40, 0.907]}""")
BOX = [0.32, 0.12, 0.927]
BOX_SIZE = [0.08, 0.08, 0.06]


def _box_distance(polyline):
    """Distance from a densely sampled polyline to the box (point-box
    distances, computed here independently of the planner's FCL scene)."""
    points = np.vstack([a + (b - a) * t for a, b in zip(polyline[:-1], polyline[1:]) for t in np.linspace(0, 1, 200)])
    outside = np.maximum(np.abs(points - BOX) - np.asarray(BOX_SIZE) / 2, 0.0)
    return float(np.linalg.norm(outside, axis=1).min())


def _touches_box(polyline, radius=0.004):
    return _box_distance(polyline) < radius - 1e-4


def test_cmms_fixed_end_carries_the_cable_clear_of_a_box(planned, tmp_path):
    from tetherplan.planners.cell import build_cell
    from tetherplan.io.task import load_task

    text = FIXED_END + f"obstacles:\n  - {{name: box, type: box, center: {BOX}, size: {BOX_SIZE}}}\n"
    path = task_file(tmp_path, text)
    # Without the slider the whole slack cable hangs from T to F: at both
    # goals that catenary lies across the box.
    task = load_task(path)
    cell = build_cell(task)
    for _, pose in task.goals:
        assert _touches_box(cell.hanging_cable(task.tail_point(pose), task.cable.length))
    result = planned(path, "omms+cmms")
    s = result["summary"]
    assert s["success"], s["failure_reason"]
    report = check_result(result)
    assert report.ok, report.problems[:5]
    held = [st for st in result["states"] if st["slider_arm"] is not None]
    assert held and all(len(st["cable"]) == 13 for st in held)  # T, S, 11 more points of the catenary to F
    for st in result["states"]:
        assert not any("box" in pair for pair in st["cable_contacts"] + st["collisions"])
        if st["slider_arm"] is not None:
            assert not _touches_box(np.asarray(st["cable"]))
            assert np.allclose(st["cable"][-1], [0.30, 0.40, 0.907])
    assert s["max_acc_deg_before_release"] <= 30.0
    again = plan_task(path, "omms+cmms")   # planned afresh
    assert json.dumps(_plan_only(result)) == json.dumps(_plan_only(again))


def test_a_fixed_end_task_on_the_defaults_plans(planned, tmp_path):
    """`cable: {mode: fixed}` and nothing more, on paper benchmark 1's goals
    from the default start: O+C plans within 30 deg and passes the checker,
    the cable ending at the default F with the default length."""
    from tetherplan.io.task import FIXED_ANCHOR, FIXED_LENGTH
    from tetherplan.paper import task_path

    source = task_path(1)
    text = source.read_text().replace("../goals.yaml", str(source.parent.parent / "goals.yaml"))
    result = planned(task_file(tmp_path, text + "cable: {mode: fixed}\n", "fixed_defaults.yaml"), "omms+cmms")
    s = result["summary"]
    assert s["success"], s["failure_reason"]
    assert s["max_acc_deg_before_release"] <= 30.0
    report = check_result(result)
    assert report.ok, report.problems[:5]
    assert result["task"]["cable"]["anchor"] == list(FIXED_ANCHOR)
    assert result["task"]["cable"]["length"] == FIXED_LENGTH
    held = [st for st in result["states"] if st["slider_arm"] is not None]
    assert held and all(np.allclose(st["cable"][-1], FIXED_ANCHOR) for st in held)


def test_cmms_fixed_end_inside_an_obstacle_is_a_reported_failure(tmp_path):
    text = FIXED_END + "obstacles:\n  - {name: cover, type: box, center: [0.30, 0.40, 0.95], size: [0.12, 0.12, 0.1]}\n"
    result = plan_task(task_file(tmp_path, text), "omms+cmms")
    assert not result["summary"]["success"]
    assert "already touches cover" in result["summary"]["failure_reason"]
    assert check_result(result).ok


def test_handover_back_and_forth(tmp_path):
    """Far left, then far right: each arm reaches only its own side, so the
    tool changes hands on the way (handover pre-grasps are checked up front).
    The tool lies along y, its tail to the right: pointing down, the only
    hand-over left a hand closing over the cable's exit, which no grasp may."""
    text = """format: tetherplan.task/1
name: across
goals:
  - {name: far_left, position: [0.45, 0.45, 1.10], rotation: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]}
  - {name: far_right, position: [0.45, -0.45, 1.10], rotation: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]}
"""
    result = plan_task(task_file(tmp_path, text), "handover")
    assert result["summary"]["success"], result["summary"]["failure_reason"]
    assert result["summary"]["counts"]["handovers"] >= 1
    report = check_result(result)
    assert report.ok, report.problems[:5]


def test_cmms_retries_with_a_shorter_alpha_s_then_the_next_grasp(tmp_path, monkeypatch):
    """SPEC §6.3: a CMMS failure is retried once with alpha_s reduced by 20 %,
    then with the next common tool grasp, a bounded number of times, and
    every attempt is reported."""
    import tetherplan.planners.cmms.planner as cmms
    from tetherplan.errors import PlanningError

    real = cmms._try_omms
    calls = []

    def failing(cell, task, arm, slider_arm, k, q_goals, alpha_s, clock, seed, room=None, hold_at_end=False,
                steep=False, held_fallback=None):
        calls.append((k, round(alpha_s, 6)))
        raise PlanningError("injected")

    monkeypatch.setattr(cmms, "_try_omms", failing)
    result = plan_task(task_file(tmp_path, SMALL), "omms+cmms")
    assert not result["summary"]["success"]
    assert [a for _, a in calls] == [0.12, 0.096] * cmms.MAX_OMMS_TRIES
    assert len({k for k, _ in calls}) == cmms.MAX_OMMS_TRIES
    reason = result["summary"]["failure_reason"]
    assert "alpha_s 0.120: injected" in reason and "alpha_s 0.096: injected" in reason

    calls.clear()

    def first_alpha_fails(cell, task, arm, slider_arm, k, q_goals, alpha_s, clock, seed, room=None, hold_at_end=False,
                steep=False, held_fallback=None):
        calls.append((k, round(alpha_s, 6)))
        if alpha_s == task.planner["alpha_s"]:
            raise PlanningError("injected")
        return real(cell, task, arm, slider_arm, k, q_goals, alpha_s, clock, seed, room, hold_at_end, steep, held_fallback)

    monkeypatch.setattr(cmms, "_try_omms", first_alpha_fails)
    result = plan_task(task_file(tmp_path, SMALL, "again.yaml"), "omms+cmms")
    assert result["summary"]["success"], result["summary"]["failure_reason"]
    assert [a for _, a in calls][:2] == [0.12, 0.096]
    assert result["summary"]["counts"]["cmms_retries"] >= 1
    assert check_result(result).ok

    # A tool grasp whose own motion cannot be planned is not retried with
    # the shorter alpha_s and does not use up one of the CMMS tries.
    calls.clear()

    def odd_omms_fail(cell, task, arm, slider_arm, k, q_goals, alpha_s, clock, seed, room=None, hold_at_end=False,
                steep=False, held_fallback=None):
        calls.append((k, round(alpha_s, 6)))
        if len({g for g, _ in calls}) % 2:
            raise cmms.OmmsNotPlanned("injected OMMS")
        raise PlanningError("injected")

    monkeypatch.setattr(cmms, "_try_omms", odd_omms_fail)
    result = plan_task(task_file(tmp_path, SMALL, "third.yaml"), "omms+cmms")
    grasps = list(dict.fromkeys(k for k, _ in calls))
    assert len(grasps) == 2 * cmms.MAX_OMMS_TRIES
    assert [a for k, a in calls if k in grasps[0::2]] == [0.12] * cmms.MAX_OMMS_TRIES
    assert [a for k, a in calls if k in grasps[1::2]] == [0.12, 0.096] * cmms.MAX_OMMS_TRIES
    assert "injected OMMS" in result["summary"]["failure_reason"]

    # A stretch no slider motion crossed is tried once more, with the steep
    # tilts, after both alpha_s.
    calls.clear()

    def unbridged(cell, task, arm, slider_arm, k, q_goals, alpha_s, clock, seed, room=None, hold_at_end=False,
                  steep=False, held_fallback=None):
        calls.append((k, round(alpha_s, 6), steep))
        raise cmms.NoSliderMotion("injected stretch", unbridged=True)

    monkeypatch.setattr(cmms, "_try_omms", unbridged)
    result = plan_task(task_file(tmp_path, SMALL, "fourth.yaml"), "omms+cmms")
    assert not result["summary"]["success"]
    assert [(a, steep) for _, a, steep in calls] == [(0.12, False), (0.096, False), (0.12, True)] * cmms.MAX_OMMS_TRIES
    assert "alpha_s 0.120, steep tilts: injected stretch" in result["summary"]["failure_reason"]


@pytest.mark.parametrize("planner", ["omms", "omms+cmms", "handover"])
def test_a_spent_time_budget_is_a_reported_failure(tmp_path, planner):
    """planner.time_budget bounds the whole plan: once spent, no further
    work starts and the failure says so, with what was tried."""
    text = SMALL.replace("seed: 3", "seed: 3\nplanner: {time_budget: 0.001}")
    result = plan_task(task_file(tmp_path, text), planner)
    s = result["summary"]
    assert not s["success"] and not result["states"]
    assert s["failure_reason"].startswith("the time budget of 0.001 s is spent; what was tried:")
    assert check_result(result).ok


def test_without_a_budget_the_clock_changes_nothing():
    from tetherplan.errors import TimeBudgetSpent
    from tetherplan.planners.types import StageClock

    free = StageClock()
    assert free.remaining() == float("inf") and free.limit(2.0) == 2.0
    free.require("anything")
    assert free.explain("why") == "why"
    spent = StageClock(budget=0.0)
    assert spent.limit(2.0) == pytest.approx(1e-3)
    with pytest.raises(TimeBudgetSpent, match=r"the time budget of 0 s was spent before the next step"):
        spent.require("the next step")


def test_every_plan_has_a_time_budget_by_default(tmp_path):
    """A task that names no budget gets 60 s for the whole plan, passed to the clock."""
    from tetherplan.io.task import load_task

    task = load_task(task_file(tmp_path, SMALL))
    assert task.planner["time_budget"] == 60.0
    text = SMALL.replace("seed: 3", "seed: 3\nplanner: {time_budget: 300}")
    assert load_task(task_file(tmp_path, text)).planner["time_budget"] == 300.0




def test_the_held_cable_keeps_a_clearance_from_the_robot(tmp_path):
    """planner.cable_robot_clearance (default 0.015 m) reaches the work cell
    that the CMMS places and moves the slider in; out of range it is refused
    by name."""
    from tetherplan.io.task import load_task
    from tetherplan.planners.cell import build_cell

    task = load_task(task_file(tmp_path, SMALL))
    assert task.planner["cable_robot_clearance"] == 0.015
    assert build_cell(task).held_cable_robot_margin == 0.015
    text = SMALL.replace("seed: 3", "seed: 3\nplanner: {cable_robot_clearance: 0}")
    assert build_cell(load_task(task_file(tmp_path, text))).held_cable_robot_margin == 0.0
    text = SMALL.replace("seed: 3", "seed: 3\nplanner: {cable_robot_clearance: 0.5}")
    with pytest.raises(tp.TaskError, match=r"task\.yaml:7: planner\.cable_robot_clearance: "
                                           r"expected a number of metres in \[0, 0\.1\], got 0\.5"):
        load_task(task_file(tmp_path, text))


# A random task (random_tasks(12, seed=0)[11]) whose goals put the tool where
# the slider rests on the cable at the start.
GOAL_AT_THE_RESTING_SLIDER = """format: tetherplan.task/1
name: goal_at_the_resting_slider
goals:
  - {name: r1, position: [0.37190120482405, -0.016731399952463366, 1.3607429494422454],
     quaternion: [0.6475841971373019, -0.29424960126433847, 0.274342716612326, 0.6471382801346116]}
  - {name: r2, position: [0.546035707394658, -0.025658230505470087, 1.3548785395614185],
     quaternion: [0.6163040559388316, 0.2235286882715571, -0.09264038221354497, 0.7494144352334501]}
  - {name: r3, position: [0.36572993408408316, 0.154624144941716, 1.099858005352475],
     quaternion: [0.08722115816424947, 0.4902602427719973, -0.3492093119879572, 0.7937822247610026]}
seed: 0
"""


def test_oc_plans_a_goal_where_the_slider_rested(tmp_path, planned):
    """The slider rests on the cable above the tool only until the cable arm
    takes it: goals that meet its rest pose are no obstacle to O+C. With
    the slider left at rest, every grasp common to the poses collides."""
    from tetherplan.errors import PlanningError
    from tetherplan.planners.cell import SLIDER_OBJECT, build_cell
    from tetherplan.planners.cmms.planner import slider_rest_pose
    from tetherplan.planners.omms import common_grasps
    from tetherplan.planners.types import StageClock

    path = task_file(tmp_path, GOAL_AT_THE_RESTING_SLIDER)
    task = tp.load_task(path)
    cell = build_cell(task)
    cell.scene.add_object(SLIDER_OBJECT, cell.slider.shapes, slider_rest_pose(cell, task), offsets=cell.slider.offsets)
    poses = [("start", task.initial_tool_pose)] + list(task.goals)
    with pytest.raises(PlanningError, match="collide with the robot or the environment"):
        common_grasps(cell, "right", poses, StageClock())
    result = planned(path, "omms+cmms")
    s = result["summary"]
    assert s["success"], s["failure_reason"]
    assert s["max_acc_deg"] <= 30.0
    assert check_result(result).ok


# A random task (random_tasks(1, seed=0)[0]) whose last goal points the tail
# away from the balancer: the straightened cable would run through the tool.
TAIL_AWAY_FROM_THE_BALANCER = """format: tetherplan.task/1
name: tail_away_from_the_balancer
goals:
  - {name: r1, position: [0.43497603714815886, -0.026917695054332808, 1.2680853808061512],
     quaternion: [-0.03815070726227679, -0.5013189687978599, -0.7361637381357878, 0.4530858259897145]}
  - {name: r2, position: [0.3464345056546082, 0.0824454421474714, 1.390969571449824],
     quaternion: [-0.2058846828641393, -0.5949999649620372, -0.6967166376318765, 0.34376222291584035]}
  - {name: r3, position: [0.5401583413105217, -0.12644495559630076, 1.4090515255291818],
     quaternion: [-0.7136672658642331, 0.12142460171972955, -0.6652055498846356, 0.18285698273173626]}
seed: 0
"""


def test_oc_keeps_the_slider_where_no_release_leaves_the_cable_clear(tmp_path, planned):
    """At a last goal whose tail points away from the balancer, the cable
    let go would straighten through the tool itself (and the slider slide
    into it): O+C plans the goals with the cable held behind the tail to the
    end, A_cc within the threshold, and says that the slider is still held.
    Where the straightened cable is clear (the start pose, the paper's
    benchmark 1), the slider is let go as before."""
    from tetherplan.planners.cell import build_cell
    from tetherplan.planners.cell import SLIDER_OBJECT
    from tetherplan.planners.cmms.planner import slider_rest_pose
    from tetherplan.planners.cmms.release import release_meets_the_tool

    path = task_file(tmp_path, TAIL_AWAY_FROM_THE_BALANCER)
    task = tp.load_task(path)
    cell = build_cell(task)
    cell.scene.add_object(SLIDER_OBJECT, cell.slider.shapes, slider_rest_pose(cell, task), offsets=cell.slider.offsets)
    assert release_meets_the_tool(cell, task, task.goals[-1][1]) == "the cable let go would straighten through the tool"
    assert release_meets_the_tool(cell, task, task.initial_tool_pose) is None
    result = planned(path, "omms+cmms")
    s = result["summary"]
    assert s["success"], s["failure_reason"]
    assert s["slider_held_at_end"]
    assert s["max_acc_deg"] <= 30.0
    assert result["states"][-1]["slider_arm"] == "left"
    assert "release" not in {state["phase"] for state in result["states"]}
    assert check_result(result).ok
    result["summary"]["slider_held_at_end"] = False
    assert any("slider_held_at_end False but the last state holds the slider" in p
               for p in check_result(result, collisions=False).problems)
    from tetherplan.paper import task_path

    bench1 = planned(task_path(1), "omms+cmms")["summary"]
    assert bench1["success"] and not bench1["slider_held_at_end"]


def test_an_oc_plan_whose_release_winds_the_cable_past_the_threshold_is_not_kept():
    """O+C bounds A_cc over the whole plan, release included: the attempt's
    failure names the first state over the threshold and its phase."""
    from types import SimpleNamespace

    from tetherplan.planners.cmms.planner import _acc_over_threshold

    states = [SimpleNamespace(acc=np.radians(a), phase=p)
              for a, p in [(0, "transfer"), (12, "transfer"), (29.9, "release"), (31, "release"), (35, "release")]]
    assert _acc_over_threshold(states[:3], np.radians(30)) is None
    reason = _acc_over_threshold(states, np.radians(30))
    assert reason == "A_cc passes 30 deg at state 3 (phase release) and reaches 35.0 deg at state 4"


def test_a_failed_step_is_banned_and_the_search_tried_again():
    """planners/replan.py: each failure bans the step it names (or the one
    `ban` picks) before the next search; the first sequence that plans is
    returned with the failures before it; none left gives None."""
    from tetherplan.planners.replan import MAX_REPLANS, first_feasible
    from tetherplan.planners.types import StageClock

    sequences = [("a", "b"), ("a", "c"), ("d",)]
    searched = []

    def search(banned):
        searched.append(set(banned))
        return next((s for s in sequences if not banned & set(s)), None)

    def attempt(found, k):
        if found != ("d",):
            exc = tp.PlanningError(f"{found[-1]} does not plan")
            exc.step = found[-1]
            raise exc
        return found, k

    assert first_feasible(StageClock(), search, attempt) == ((("d",), 2), ["b does not plan", "c does not plan"])
    assert searched == [set(), {"b"}, {"b", "c"}]
    found, failures = first_feasible(StageClock(), search, attempt, ban=lambda exc, found: found[0])
    assert found == (("d",), 1) and failures == ["b does not plan"]
    endless = first_feasible(StageClock(), lambda banned: ("x",), lambda found, k: attempt(("x",), k))
    assert endless == (None, ["x does not plan"] * MAX_REPLANS)
    assert first_feasible(StageClock(), lambda banned: None, attempt) == (None, [])


def test_the_rrt_node_budget_is_a_whole_number_in_range(tmp_path):
    """planner.rrt_nodes (default 8000) is RRT-Connect's budget per query;
    a fraction or a budget too small to search with is refused by name."""
    from tetherplan.io.task import load_task

    assert load_task(task_file(tmp_path, SMALL)).planner["rrt_nodes"] == 8000
    text = SMALL.replace("seed: 3", "seed: 3\nplanner: {rrt_nodes: 500}")
    assert load_task(task_file(tmp_path, text)).planner["rrt_nodes"] == 500
    for bad in ("2.5", "10"):
        text = SMALL.replace("seed: 3", f"seed: 3\nplanner: {{rrt_nodes: {bad}}}")
        with pytest.raises(tp.TaskError, match=r"planner\.rrt_nodes: expected a whole number of tree nodes "
                                               r"in \[100, 10000000\], got " + bad.replace(".", r"\.")):
            load_task(task_file(tmp_path, text))
