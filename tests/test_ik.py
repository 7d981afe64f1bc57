"""IK round trips: every target is the FK of a random in-limit configuration,
so it is reachable; the solver must find some configuration reaching it."""

import numpy as np
import pytest

from conftest import random_configurations

POSITION_TOLERANCE = 1e-5
ROTATION_TOLERANCE = 1e-4


def rotation_error(a, b):
    c = np.clip((np.trace(a[:3, :3].T @ b[:3, :3]) - 1.0) / 2.0, -1.0, 1.0)
    return float(np.arccos(c))


@pytest.mark.parametrize("arm", ["right", "left"])
def test_round_trip_success_rate(nextage, arm):
    qs = random_configurations(nextage, arm, 1000, seed=11 if arm == "right" else 12)
    targets = nextage.fk_batch(arm, qs)
    solutions = nextage.ik_batch(arm, targets, rng_seed=3)
    solved = ~np.isnan(solutions).any(axis=1)
    assert solved.mean() >= 0.995, f"{arm}: {solved.sum()} / {len(qs)} solved"
    lo, hi = nextage.limits(arm)
    reached = nextage.fk_batch(arm, solutions[solved])
    for q, pose, target in zip(solutions[solved], reached, targets[solved]):
        assert np.all(q >= lo) and np.all(q <= hi)
        assert np.linalg.norm(pose[:3, 3] - target[:3, 3]) <= POSITION_TOLERANCE
        assert rotation_error(pose, target) <= ROTATION_TOLERANCE


def test_batch_equals_single_calls_and_is_deterministic(nextage):
    qs = random_configurations(nextage, "right", 20, seed=21)
    targets = nextage.fk_batch("right", qs)
    batch = nextage.ik_batch("right", targets, rng_seed=8)
    np.testing.assert_array_equal(batch, nextage.ik_batch("right", targets, rng_seed=8))
    # Item seeds come from (batch seed, index): a batch of one at index 0
    # reproduces the first row.
    np.testing.assert_array_equal(batch[:1], nextage.ik_batch("right", targets[:1], rng_seed=8))
    assert nextage.ik("right", targets[0], rng_seed=5) is not None
    np.testing.assert_array_equal(nextage.ik("right", targets[0], rng_seed=5),
                                  nextage.ik("right", targets[0], rng_seed=5))


def test_seed_picks_the_nearby_solution(nextage):
    q_true = np.array([0.3, -0.7, -1.6, -0.4, 0.5, -0.9])
    target = nextage.fk("right", q_true)
    q = nextage.ik("right", target, seed=q_true + 0.03)
    assert np.linalg.norm(q - q_true) < 1e-3
    # A per-pose seed array in a batch does the same.
    batch = nextage.ik_batch("right", target[None], seeds=(q_true + 0.03)[None])
    np.testing.assert_allclose(batch[0], q, atol=1e-12)


def test_unreachable_pose_returns_none_and_nan(nextage):
    far = np.eye(4)
    far[:3, 3] = [2.5, 0.0, 1.2]
    assert nextage.ik("right", far, max_attempts=5) is None
    q = nextage.ik_batch("right", np.stack([far, nextage.fk("right", nextage.home("right"))]),
                         max_attempts=5)
    assert np.isnan(q[0]).all() and not np.isnan(q[1]).any()


def test_ik_reports_attempts(nextage):
    target = nextage.fk("left", nextage.home("left"))
    q, info = nextage.ik_with_info("left", target, seed=nextage.home("left"))
    assert info.success and info.attempts == 1
    assert info.position_error <= POSITION_TOLERANCE


def test_arms_are_mirror_images(nextage):
    """NEXTAGE is symmetric about the xz plane: the left arm at the mirrored
    configuration reaches the mirrored pose (z- and x-axis joints flip sign)."""
    flip = np.array([-1, 1, 1, -1, 1, -1])
    mirror = np.diag([1.0, -1.0, 1.0, 1.0])
    hand = np.diag([1.0, -1.0, 1.0, 1.0])  # the URDF's left hand frame flips its y axis
    for q in random_configurations(nextage, "right", 50, seed=31):
        np.testing.assert_allclose(nextage.fk("left", q * flip),
                                   mirror @ nextage.fk("right", q) @ hand, atol=1e-12)


def test_wild_seed_is_clamped(nextage):
    pose = nextage.fk("right", nextage.home("right"))
    seed = nextage.home("right").copy()
    seed[0] = 1e200
    q = nextage.ik("right", pose, seed=seed)
    assert q is not None
    assert not np.isnan(nextage.ik_batch("right", pose[None], seeds=seed)).any()


def test_single_call_matches_batch_row_zero(nextage):
    qs = random_configurations(nextage, "left", 5, seed=41)
    targets = nextage.fk_batch("left", qs)
    np.testing.assert_array_equal(nextage.ik("left", targets[0], rng_seed=9),
                                  nextage.ik_batch("left", targets, rng_seed=9)[0])


def test_failure_reports_no_residual(nextage):
    far = np.eye(4)
    far[:3, 3] = [3.0, 0, 0]
    q, info = nextage.ik_with_info("right", far, max_attempts=3)
    assert q is None and not info.success
    assert np.isnan(info.position_error) and np.isnan(info.rotation_error)


def test_continuous_joint_wraps_and_keeps_full_range(tmp_path, nextage):
    import yaml

    import tetherplan as tp

    text = open(nextage.urdf_path).read()
    start = text.index('<joint name="RARM_JOINT5" type="revolute">')
    end = text.index("</joint>", start)
    joint = text[start:end].replace('type="revolute"', 'type="continuous"')
    (tmp_path / "nextage.urdf").write_text(text[:start] + joint + text[end:])
    doc = yaml.safe_load(open(nextage.description.path))
    (tmp_path / "robot.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    robot = tp.Robot.load(tmp_path / "robot.yaml")
    lo, hi = robot.limits("right")
    assert lo[5] == -np.pi and hi[5] == np.pi
    q = robot.home("right").copy()
    q[5] = np.pi - 1e-3
    target = robot.fk("right", q)
    solution = robot.ik("right", target, seed=q)
    assert solution is not None
    np.testing.assert_allclose(robot.fk("right", solution), target, atol=1e-5)
