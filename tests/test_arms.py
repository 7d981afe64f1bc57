"""Any arm, any dual-arm robot: the planners take their arms from the robot
and the task. The paper's benchmarks mirrored to the robot's left side and
planned with the left arm holding the tool pass the independent checker,
O+C within its bound; O and O+C plan on dual_panda with either arm; and a
plan that breaks a structural invariant is never reported as a success."""

import numpy as np
import pytest

import tetherplan as tp
from tetherplan.io.mirror import mirrored_task
from tetherplan.io.task import task_from_dict
from tetherplan.paper import task_path
from tetherplan.planners.cell import build_cell
from tetherplan.planners.invariants import checked
from tetherplan.planners.omms import plan_omms

MIRRORED = (2, 4)      # paper benchmarks planned mirrored (both plan in seconds with every planner)
THRESHOLD_DEG = 30.0


def mirrored_bench(number):
    return mirrored_task(tp.load_task(task_path(number)), "left")


def test_mirroring_reflects_the_goals_through_the_sagittal_plane():
    task = tp.load_task(task_path(1))
    m = mirrored_task(task, "left")
    flip = np.diag([1.0, -1.0, 1.0])
    for (_, a), (_, b) in zip(task.goals, m.goals):
        np.testing.assert_allclose(b[:3, 3], flip @ a[:3, 3], atol=1e-12)
        np.testing.assert_allclose(b[:3, :3], flip @ a[:3, :3] @ flip, atol=1e-9)
        assert np.linalg.det(b[:3, :3]) == pytest.approx(1.0)
    assert m.planner["holding_arm"] == "left" and task.planner["holding_arm"] == "right"
    np.testing.assert_allclose(mirrored_task(m).goals[0][1], task.goals[0][1], atol=1e-9)


@pytest.mark.parametrize("planner", ["omms", "omms+cmms", "handover"])
@pytest.mark.parametrize("number", MIRRORED)
def test_mirrored_benchmark_with_the_left_arm_passes_the_checker(planned, number, planner):
    result = planned(mirrored_bench(number), planner)
    s = result["summary"]
    assert s["success"], s["failure_reason"]
    report = tp.check_result(result)
    assert report.ok, report.problems[:5]
    held = [st for st in result["states"] if st["holding_arm"] is not None]
    if planner != "handover":
        assert {st["holding_arm"] for st in held} == {"left"}
    if planner == "omms+cmms":
        assert s["max_acc_deg"] <= THRESHOLD_DEG
        assert {st["slider_arm"] for st in result["states"] if st["slider_arm"]} == {"right"}


def panda_bench4(arm):
    d = tp.load_task(task_path(4)).to_dict()
    d.pop("source")
    d["robot"] = "dual_panda"
    task = task_from_dict(d, name="bench4_dual_panda")
    return task if arm == "right" else mirrored_task(task, "left")


@pytest.mark.parametrize("planner", ["omms", "omms+cmms"])
@pytest.mark.parametrize("arm", ["right", "left"])
def test_dual_panda_plans_with_either_arm(planned, arm, planner):
    result = planned(panda_bench4(arm), planner)
    s = result["summary"]
    assert s["success"], s["failure_reason"]
    assert {st["holding_arm"] for st in result["states"] if st["holding_arm"]} == {arm}
    # Limits, continuity, tool poses, the cable and A_cc; collisions of the
    # Panda's mesh links are compared with PyBullet in test_plan_arm.
    report = tp.check_result(result, collisions=False)
    assert report.ok, report.problems[:5]
    if planner == "omms+cmms":
        assert s["max_acc_deg"] <= THRESHOLD_DEG


def test_a_fixed_end_cable_drawn_longer_than_it_is_breaks_an_invariant():
    data = tp.load_task(task_path(4)).to_dict()
    data["cable"] = {"mode": "fixed"}
    task = task_from_dict(data, name="fixed_b4")
    cell = build_cell(task)
    plan = plan_omms(cell, task)
    assert plan.success and checked(cell, task, plan) is plan
    state = plan.states[len(plan.states) // 2]
    t, f = np.asarray(state.cable[0], float), np.asarray(state.cable[-1], float)
    # Through a point half a metre below the middle of T -> F: longer than 1.1 m.
    state.cable = np.array([t, 0.5 * (t + f) - [0.0, 0.0, 0.5], f])
    broken = checked(cell, task, plan)
    assert not broken.success and "longer than the cable (1.1 m)" in broken.failure_reason


def test_a_plan_that_breaks_an_invariant_is_a_failure_naming_it():
    task = tp.load_task(task_path(4))
    cell = build_cell(task)
    plan = plan_omms(cell, task)
    assert plan.success and checked(cell, task, plan) is plan
    held = next(i for i, s in enumerate(plan.states) if s.holding_arm)
    plan.states[held + 5].q["right"] = plan.states[held + 5].q["right"] + 0.3
    broken = checked(cell, task, plan)
    assert not broken.success
    assert f"states {held + 4}-{held + 5}: the right arm jumps" in broken.failure_reason
    assert "the tool is" in broken.failure_reason and "away from the right hand's grasp" in broken.failure_reason
