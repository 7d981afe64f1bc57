"""Arm motion planning: valid, discretised, reproducible paths; failures that
say why."""

import numpy as np
import pytest

import tetherplan as tp
from tetherplan.errors import MotionEndInvalid

RESOLUTION = 0.02


@pytest.fixture(scope="module", params=["nextage", "dual_panda"])
def robot(request):
    return tp.Robot.load(request.param)


def straight_line_valid(scene, arm, qa, qb, q_other):
    steps = int(np.ceil(np.abs(qb - qa).max() / RESOLUTION)) + 1
    line = np.linspace(qa, qb, steps)
    other = np.repeat(q_other[None], steps, axis=0)
    ok, _ = scene.check_path(line, other) if arm == "right" else scene.check_path(other, line)
    return ok.all()


def blocked_pair(robot, scene, arm, q_other, seed):
    """Two valid configurations whose straight joint-space segment collides.
    Drawn around home: uniform samples over the whole range include poses
    folded behind the torso that no planner connects in seconds."""
    lo, hi = robot.limits(arm)
    rng = np.random.default_rng(seed)
    candidates = np.clip(robot.home(arm) + rng.uniform(-1.0, 1.0, (400, len(lo))), lo, hi)
    other = np.repeat(q_other[None], len(candidates), axis=0)
    ok, _ = scene.check_path(candidates, other) if arm == "right" else scene.check_path(other, candidates)
    valid = candidates[ok]
    for qa, qb in zip(valid[::2], valid[1::2]):
        if not straight_line_valid(scene, arm, qa, qb, q_other):
            return qa, qb
    raise AssertionError("no blocked pair found")


def assert_valid_path(scene, arm, path, q_start, q_goal, q_other):
    np.testing.assert_array_equal(path[0], q_start)
    np.testing.assert_allclose(path[-1], q_goal, atol=1e-12)
    assert np.abs(np.diff(path, axis=0)).max() <= RESOLUTION + 1e-12
    other = np.repeat(q_other[None], len(path), axis=0)
    ok, pairs = scene.check_path(path, other) if arm == "right" else scene.check_path(other, path)
    assert ok.all(), [p for p in pairs if p][:3]


@pytest.mark.parametrize("arm", ["right", "left"])
def test_plan_around_obstacles_is_valid_and_reproducible(robot, arm):
    scene = tp.Scene(robot)
    q_other = robot.home("left" if arm == "right" else "right")
    q_start, q_goal = blocked_pair(robot, scene, arm, q_other, seed=3 if arm == "right" else 4)
    path = scene.plan_arm(arm, q_start, q_goal, q_other, seed=7, time_limit=5.0)
    assert_valid_path(scene, arm, path, q_start, q_goal, q_other)
    again = scene.plan_arm(arm, q_start, q_goal, q_other, seed=7, time_limit=5.0)
    np.testing.assert_array_equal(path, again)
    # Another scene built the same way, after other queries: still the same path.
    other_scene = tp.Scene(robot)
    other_scene.plan_arm(arm, q_goal, q_start, q_other, seed=1, time_limit=5.0)
    np.testing.assert_array_equal(path, other_scene.plan_arm(arm, q_start, q_goal, q_other, seed=7, time_limit=5.0))


def test_direct_path_when_the_segment_is_free(robot):
    scene = tp.Scene(robot)
    q_start = robot.home("right")
    q_goal = q_start + 0.1
    path = scene.plan_arm("right", q_start, q_goal, robot.home("left"))
    assert len(path) == int(np.ceil(0.1 / RESOLUTION - 1e-9)) + 1
    assert_valid_path(scene, "right", path, q_start, q_goal, robot.home("left"))


def test_plan_against_a_moving_other_arm(nextage):
    scene = tp.Scene(nextage)
    left_path = np.linspace(nextage.home("left"), nextage.home("left") + [0.3, -0.3, 0.4, 0, 0, 0], 6)
    q_start, q_goal = nextage.home("right"), nextage.home("right") + [0.2, -0.4, 0.5, 0.3, 0, 0]
    path = scene.plan_arm("right", q_start, q_goal, nextage.home("left"), other_path=left_path, seed=2)
    for q_left in left_path:
        assert_valid_path(scene, "right", path, q_start, q_goal, q_left)


def test_start_in_collision_names_the_pair(nextage):
    scene = tp.Scene(nextage)
    tcp = nextage.fk("right", nextage.home("right"))[:3, 3]
    scene.add_box("crate", tcp, [0.15, 0.15, 0.15])
    with pytest.raises(tp.PlanningError, match=r"right arm: start is in collision: .*crate"):
        scene.plan_arm("right", nextage.home("right"), nextage.home("right") + 0.2, nextage.home("left"))


def test_goal_outside_limits_names_the_joint(nextage):
    scene = tp.Scene(nextage)
    goal = nextage.home("right").copy()
    goal[2] = 0.0  # JOINT2's planning range ends at -5 degrees
    with pytest.raises(tp.PlanningError, match=r"goal is outside the planning limits: joint RARM_JOINT2 = 0"):
        scene.plan_arm("right", nextage.home("right"), goal, nextage.home("left"))


def test_time_limit_reported(nextage):
    scene = tp.Scene(nextage)
    q_start, q_goal = blocked_pair(nextage, scene, "right", nextage.home("left"), seed=3)
    with pytest.raises(tp.PlanningError, match=r"no path found within \d+ tree nodes / 1e-09 s"):
        scene.plan_arm("right", q_start, q_goal, nextage.home("left"), time_limit=1e-9)


def test_a_query_ends_on_its_node_budget_not_on_the_clock(nextage):
    """Behind a wall and under a roof, with a budget of 300 tree nodes: the
    query fails once its trees hold 300 nodes (RRT-Connect's connect step
    may add a few more), the same count whether it was given 5 s or 60 s,
    so a loaded machine gives the answer a quiet one does."""
    scene = tp.Scene(nextage)
    scene.add_box("wall", [0.35, -0.2, 1.1], [0.3, 0.02, 0.5])
    scene.add_box("roof", [0.35, -0.35, 1.36], [0.3, 0.3, 0.02])
    lo, hi = nextage.limits("right")
    rng = np.random.default_rng(1)
    q_left = nextage.home("left")
    drawn = np.clip(nextage.home("right") + rng.uniform(-1.2, 1.2, (200, 6)), lo, hi)
    ok, _ = scene.check_path(drawn, np.repeat(q_left[None], len(drawn), axis=0))
    q_start, q_goal = drawn[ok][0], drawn[ok][1]
    reasons = []
    for seconds in (5.0, 60.0):
        with pytest.raises(tp.PlanningError, match=r"no path found within (\d+) tree nodes") as failed:
            scene.plan_arm("right", q_start, q_goal, q_left, seed=7, time_limit=seconds, max_nodes=300)
        reasons.append(str(failed.value).split(" / ")[0])
        assert 300 <= int(reasons[-1].split()[-3]) < 340, reasons[-1]
    assert reasons[0] == reasons[1]
    with pytest.raises(ValueError, match=r"max_nodes: expected a whole number >= 2, got 1"):
        scene.plan_arm("right", q_start, q_goal, q_left, max_nodes=1)


def test_bad_planning_arguments(nextage):
    scene = tp.Scene(nextage)
    home_r, home_l = nextage.home("right"), nextage.home("left")
    with pytest.raises(ValueError, match=r"q_goal: contains NaN"):
        scene.plan_arm("right", home_r, home_r * np.nan, home_l)
    with pytest.raises(ValueError, match=r"q_other: expected shape \(6,\)"):
        scene.plan_arm("right", home_r, home_r, home_l[:3])
    with pytest.raises(ValueError, match=r"arm: unknown arm 'up'"):
        scene.plan_arm("up", home_r, home_r, home_l)
    with pytest.raises(ValueError, match=r"time_limit: expected a positive number"):
        scene.plan_arm("right", home_r, home_r, home_l, time_limit=0)
    with pytest.raises(ValueError, match=r"seed: expected a non-negative integer"):
        scene.plan_arm("right", home_r, home_r, home_l, seed=-2)


def test_the_cable_behind_the_tool_may_take_any_of_its_stretches(nextage):
    """tool_cable with alternative stretches: a state is valid when the
    cable along any one of them is clear. A crate where the first stretch
    ends blocks the start for that stretch alone; with a sideways stretch
    besides, the motion is planned, and at every state one of the two is
    clear (checked here, independently, state by state). A lowest height
    above every stretch's end blocks the start, and says so."""
    scene = tp.Scene(nextage)
    q_left, q_start = nextage.home("left"), nextage.home("right")
    q_goal = q_start + [0.15, -0.1, 0.1, 0.0, 0.0, 0.0]
    tail, normal, length = np.array([0.0, 0.0, 0.05]), np.array([0.0, 0.0, 1.0]), 0.12
    side = np.array([[0.0, length, 0.0]])
    start_tcp = nextage.fk("right", q_start)
    anchor = start_tcp[:3, 3] + [0.0, 0.0, 0.6]
    blocked_end = start_tcp[:3, :3] @ (tail + length * normal) + start_tcp[:3, 3]
    scene.add_box("crate", blocked_end, [0.05, 0.05, 0.05])
    with pytest.raises(MotionEndInvalid, match=r"start is in collision: .*crate"):
        scene.plan_arm("right", q_start, q_goal, q_left, tool_cable=(tail, normal, length, anchor))
    path = scene.plan_arm("right", q_start, q_goal, q_left, seed=3,
                          tool_cable=(tail, normal, length, anchor, side, -np.inf, anchor, 0.0))
    tcp = nextage.fk_batch("right", path)
    clear = []
    for offset in (length * normal, side[0]):
        t = np.einsum("nij,j->ni", tcp[:, :3, :3], tail) + tcp[:, :3, 3]
        s = np.einsum("nij,j->ni", tcp[:, :3, :3], tail + offset) + tcp[:, :3, 3]
        cables = np.stack([t, s, np.broadcast_to(anchor, t.shape)], axis=1)
        ok, _ = scene.check_states({"right": path, "left": np.repeat(q_left[None], len(path), axis=0)}, cables)
        clear.append(np.asarray(ok))
    assert not clear[0][0] and clear[1][0]
    assert (clear[0] | clear[1]).all()
    scene.remove("crate")
    too_low = "start is in collision: the room behind the tail ends below the slider's lowest height or beyond"
    with pytest.raises(MotionEndInvalid, match=too_low):
        scene.plan_arm("right", q_start, q_goal, q_left, tool_cable=(tail, normal, length, anchor, side, 5.0, anchor, 0.0))
    # Out of reach: a ball around the anchor that no stretch's end lies in.
    with pytest.raises(MotionEndInvalid, match=too_low):
        scene.plan_arm("right", q_start, q_goal, q_left, tool_cable=(tail, normal, length, anchor, side, -np.inf, anchor, 0.3))
    with pytest.raises(ValueError, match=r"alternative offsets: expected a \(K, 3\) array"):
        scene.plan_arm("right", q_start, q_goal, q_left, tool_cable=(tail, normal, length, anchor, side[0], 0.0, anchor, 0.0))
