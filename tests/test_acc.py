"""Angle accumulation A_cc (SPEC §4, docs/angle_accumulation.md): the 2-D
cases of paper Fig. 3, subdivision of sparse states, a NumPy reference on
random 3-D paths, argument errors and β from the NEXTAGE gripper."""

import math

import numpy as np

from tetherplan.verify.acc_reference import reference_acc
import pytest

from tetherplan.cable.acc import ACC_THRESHOLD, DEFAULT_TAIL, DEFAULT_TAIL_NORMAL, MIN_GRASP_ANGLE, AccResult, angle_accumulation, grasp_angle, grasp_angle_of_points, gripper_points, side_axis

TAIL = np.array(DEFAULT_TAIL)
NORMAL = np.array(DEFAULT_TAIL_NORMAL)
U = np.array([0.0, 0.0, -1.0])  # the hand below the tool, as for a grasp from above
TWO_PI = 2.0 * np.pi


def rotation(axis, angle):
    """Rodrigues, vectorised over angle: (K,) -> (K, 3, 3)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    a = np.atleast_1d(np.asarray(angle, float))[:, None, None]
    return np.eye(3) + np.sin(a) * kx + (1.0 - np.cos(a)) * (kx @ kx)


def rotations_from_vectors(w):
    """(K, 3) rotation vectors -> (K, 3, 3)."""
    theta = np.linalg.norm(w, axis=1)
    k = w / np.maximum(theta, 1e-300)[:, None]
    kx = np.zeros((len(w), 3, 3))
    kx[:, 0, 1], kx[:, 0, 2], kx[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    kx -= kx.transpose(0, 2, 1)
    s, c = np.sin(theta)[:, None, None], np.cos(theta)[:, None, None]
    return np.eye(3) + s * kx + (1.0 - c) * (kx @ kx)


def poses_from(r, t):
    out = np.tile(np.eye(4), (len(r), 1, 1))
    out[:, :3, :3] = r
    out[:, :3, 3] = t
    return out


SOME_POSE = poses_from(rotation([1.0, 2.0, -0.5], 0.7), [[0.4, -0.1, 1.1]])[0]


def anchor_circle(turn, states, pose=SOME_POSE, u=U, length=0.5):
    """The tool held at `pose`, the anchor circling T in the (υ, u) plane,
    starting straight behind the tail and turning by `turn` towards u."""
    theta = np.linspace(0.0, turn, states)
    in_tool = TAIL + length * (np.cos(theta)[:, None] * NORMAL + np.sin(theta)[:, None] * u)
    anchors = in_tool @ pose[:3, :3].T + pose[:3, 3]
    return np.repeat(pose[None], states, axis=0), anchors, theta


def tool_turn(turn, states, u=U):
    """The same relative motion made by the tool: the anchor fixed, the tool
    turning by −θ about the plane normal through T, so that interpolating
    its poses (slerp, lerp) reproduces the motion between sparse states."""
    theta = np.linspace(0.0, turn, states)
    r = rotation(np.cross(NORMAL, u), -theta)
    t = TAIL - r @ TAIL
    return poses_from(r, t), np.repeat([TAIL + 0.5 * NORMAL], states, axis=0), theta


# -- (a)-(c): paper Fig. 3 in 2-D ----------------------------------------

def test_full_turn_towards_the_hand_accumulates_two_pi_minus_beta():
    beta = 0.6
    poses, anchors, theta = anchor_circle(TWO_PI, 721)
    r = angle_accumulation(poses, anchors, TAIL, NORMAL, U, beta)
    assert isinstance(r, AccResult) and len(r) == 721
    np.testing.assert_allclose(r.phi_unwrapped, theta, atol=1e-9)
    np.testing.assert_allclose(r.bending, np.minimum(theta, TWO_PI - theta), atol=1e-9)
    np.testing.assert_allclose(r.acc_ee, np.maximum(0.0, theta - beta), atol=1e-9)
    assert np.all(r.acc_tool == 0.0)
    np.testing.assert_allclose(r.acc, r.acc_ee + r.acc_tool, rtol=0, atol=0)
    assert r.max_acc == pytest.approx(TWO_PI - beta, abs=1e-9)
    assert int(np.argmax(r.acc)) == 720
    assert (r.subdivisions, r.unresolved, r.midpoints) == (0, 0, 0)
    # Within the permissible zone up to β, then over the threshold 30 degrees later.
    first_over = int(np.argmax(r.acc > ACC_THRESHOLD))
    assert theta[first_over] == pytest.approx(beta + ACC_THRESHOLD, abs=TWO_PI / 720)


def test_full_turn_away_from_the_hand_winds_around_the_tool():
    poses, anchors, theta = anchor_circle(-TWO_PI, 721)
    r = angle_accumulation(poses, anchors, TAIL, NORMAL, U, 0.6)
    np.testing.assert_allclose(r.phi_unwrapped, theta, atol=1e-9)
    assert np.all(r.acc_ee == 0.0)
    np.testing.assert_allclose(r.acc_tool, np.maximum(0.0, -theta - np.pi / 2), atol=1e-9)
    assert r.acc_tool[-1] == pytest.approx(1.5 * np.pi, abs=1e-9)
    assert r.acc[-1] == pytest.approx(1.5 * np.pi, abs=1e-9)


def test_passing_behind_the_tail_keeps_accumulating():
    poses, anchors, theta = anchor_circle(1.2 * np.pi, 121)
    r = angle_accumulation(poses, anchors, TAIL, NORMAL, U, np.pi / 2)
    assert np.all(np.diff(r.phi_unwrapped) > 0.0)
    peak = int(np.argmax(r.bending))
    assert theta[peak] == pytest.approx(np.pi, abs=1e-9) and r.bending[peak] == pytest.approx(np.pi)
    assert np.all(np.diff(r.bending[peak:]) < 0.0)  # the bending turns back...
    assert r.phi[-1] == pytest.approx(-0.8 * np.pi, abs=1e-9)  # ...and so does φ,
    assert r.phi_unwrapped[-1] == pytest.approx(1.2 * np.pi, abs=1e-9)  # Φ does not
    assert r.acc[-1] == pytest.approx(0.7 * np.pi, abs=1e-9)


def test_hand_side_follows_u_not_a_fixed_axis():
    # The same motion with the hand on the other side is a turn around the tool.
    poses, anchors, _ = anchor_circle(np.pi, 181)
    towards = angle_accumulation(poses, anchors, TAIL, NORMAL, U, 0.6)
    away = angle_accumulation(poses, anchors, TAIL, NORMAL, -U, 0.6)
    np.testing.assert_allclose(towards.phi_unwrapped[:-1], -away.phi_unwrapped[:-1], atol=1e-9)
    assert away.acc_ee.max() == 0.0 and away.acc_tool[-2] > 0.0


# -- (d): β clamping -------------------------------------------------------

def test_grasp_angle_of_points_is_clamped_to_zero_and_a_right_angle():
    beyond = [[-0.16, 0.0, 0.05]]  # past the tail: 45 degrees of bending reach it
    assert grasp_angle_of_points(beyond, TAIL, NORMAL) == pytest.approx(np.pi / 4)
    tool_side = [[0.0, 0.0, -0.05], [-0.11, 0.0, 0.04], [0.1, 0.03, 0.0]]
    assert grasp_angle_of_points(tool_side, TAIL, NORMAL) == np.pi / 2
    assert grasp_angle_of_points(tool_side + beyond, TAIL, NORMAL) == pytest.approx(np.pi / 4)
    assert grasp_angle_of_points(np.zeros((0, 3)), TAIL, NORMAL) == np.pi / 2
    assert grasp_angle_of_points([[-0.3, 0.0, 0.0]], TAIL, NORMAL) == MIN_GRASP_ANGLE > 0.0
    assert grasp_angle_of_points([TAIL, [0.0, 0.0, 0.1]], TAIL, NORMAL) == np.pi / 2  # T itself skipped


# -- (e): subdivision of sparse states ----------------------------------

def test_sparse_full_turn_is_subdivided_to_the_dense_answer():
    dense = angle_accumulation(*tool_turn(TWO_PI, 721)[:2], TAIL, NORMAL, U, 0.6)
    sparse = angle_accumulation(*tool_turn(TWO_PI, 5)[:2], TAIL, NORMAL, U, 0.6)  # 90 degree steps
    assert dense.subdivisions == 0
    assert dense.phi_unwrapped[-1] == pytest.approx(TWO_PI, abs=1e-9)
    assert sparse.phi_unwrapped[-1] == pytest.approx(dense.phi_unwrapped[-1], abs=1e-9)
    np.testing.assert_allclose(sparse.phi_unwrapped, dense.phi_unwrapped[::180], atol=1e-9)
    assert sparse.unresolved == 0 and len(sparse) == 5
    # 150 degree steps: without bisection the wrap alone would still get them
    # right, but each is bisected and reported.
    back = angle_accumulation(*tool_turn(-2.5 * np.pi, 4)[:2], TAIL, NORMAL, U, 0.6)
    assert back.phi_unwrapped[-1] == pytest.approx(-2.5 * np.pi, abs=1e-9)
    # Each 150° step is halved twice, to pieces under 45°: 3 midpoints apiece.
    assert (back.subdivisions, back.midpoints, back.unresolved) == (3, 9, 0)
    assert back.acc_tool[-1] == pytest.approx(2.0 * np.pi, abs=1e-9)
    flagged = angle_accumulation(*tool_turn(-2.5 * np.pi, 4)[:2], TAIL, NORMAL, U, 0.6, max_depth=0)
    assert flagged.unresolved_steps.tolist() == [1, 2, 3]


def test_sparse_steps_beyond_a_half_turn_follow_the_interpolation():
    # 240 degree anchor steps around a still tool: the anchor's straight
    # interpolation cuts the circle, it does not go the long way round. What
    # is output is what the interpolated motion did, consistently.
    poses, anchors, _ = anchor_circle(TWO_PI * 4 / 3, 3)
    r = angle_accumulation(poses, anchors, TAIL, NORMAL, U, 0.6)
    assert r.unresolved == 0 and r.subdivisions == 2
    assert r.phi_unwrapped.tolist() == pytest.approx([0.0, -2 * np.pi / 3, -4 * np.pi / 3], abs=1e-9)


def test_exact_half_turn_steps_are_reported_unresolved():
    # A tool half turn per step: slerp's way round is set by quaternion signs,
    # not by the motion; the steps are still accumulated (one way) and listed.
    r = angle_accumulation(*tool_turn(TWO_PI, 3)[:2], TAIL, NORMAL, U, 0.6)
    assert r.unresolved_steps.tolist() == [1, 2] and r.unresolved == 2
    assert math.remainder(r.phi_unwrapped[-1], TWO_PI) == pytest.approx(0.0, abs=1e-9)
    # The anchor jumping from behind the tail to in front of it, along the
    # tool axis: its interpolation passes through T, where there is no cable
    # direction. Φ takes wrap's (−π, π] convention: +π.
    poses = np.repeat(np.eye(4)[None], 2, axis=0)
    anchors = [TAIL + 0.5 * NORMAL, TAIL - 0.5 * NORMAL]
    r = angle_accumulation(poses, anchors, TAIL, NORMAL, U, 0.6)
    assert r.unresolved_steps.tolist() == [1]
    assert r.bending[1] == pytest.approx(np.pi) and r.phi[1] == pytest.approx(np.pi)
    assert r.phi_unwrapped[1] == pytest.approx(np.pi, abs=1e-12)


# -- (f): random paths against a NumPy reference ----------------------

def wrap(x):
    return np.pi - np.mod(np.pi - x, TWO_PI)  # into (−π, π]


def reference(poses, anchors, tail, normal, u, beta):
    """The package's plain NumPy statement of the metric (acc_reference.py,
    also used by `tetherplan check`), without subdivision."""
    bending, unwrapped, acc, acc_ee, acc_tool, sparse = reference_acc(poses, anchors, tail, normal, u, beta)
    alpha = _alpha(poses, anchors, tail)
    phi = np.where(alpha @ u >= 0, bending, -bending)
    return dict(bending=bending, phi=np.where(phi <= -np.pi, np.pi, phi), phi_unwrapped=unwrapped, acc=acc,
                acc_ee=acc_ee, acc_tool=acc_tool, sparse=len(sparse))


def _alpha(poses, anchors, tail):
    r, t = poses[:, :3, :3], poses[:, :3, 3]
    alpha = np.einsum("nji,nj->ni", r, anchors - (r @ tail + t))
    return alpha / np.linalg.norm(alpha, axis=1, keepdims=True)


def smooth(rng, s, terms=3, amplitude=1.0, max_frequency=3.0):
    """A random smooth function of s in [0, 1], (len(s),)."""
    a = rng.uniform(0.0, amplitude, terms)
    f = rng.uniform(0.3, max_frequency, terms)
    p = rng.uniform(0.0, TWO_PI, terms)
    return (a[:, None] * np.sin(TWO_PI * f[:, None] * s + p[:, None])).sum(axis=0)


def random_path(rng, states, planar):
    """Random smooth tool motion (rotation drifting about a random moving
    axis, translation), random tail geometry, and a cable direction in Σt
    that winds up to two turns either way; `planar` keeps it within 23
    degrees of the (υ, u) plane."""
    s = np.linspace(0.0, 1.0, states)
    normal = rng.normal(size=3)
    normal /= np.linalg.norm(normal)
    u = np.cross(normal, rng.normal(size=3))
    u /= np.linalg.norm(u)
    w = np.cross(normal, u)
    tail = rng.uniform(-0.15, 0.15, 3)
    beta = rng.uniform(0.05, np.pi / 2)
    theta = rng.uniform(-4 * np.pi, 4 * np.pi) * s + smooth(rng, s)
    psi = smooth(rng, s, amplitude=0.4 / 3) if planar else 1.4 * np.sin(smooth(rng, s, amplitude=1.5))
    direction = np.cos(psi)[:, None] * (np.cos(theta)[:, None] * normal + np.sin(theta)[:, None] * u) \
        + np.sin(psi)[:, None] * w
    length = 0.2 + 0.6 * (0.5 + 0.5 * np.sin(smooth(rng, s)))
    r0 = rotations_from_vectors(rng.normal(size=(1, 3)))[0]
    drift = np.stack([smooth(rng, s, amplitude=0.8) for _ in range(3)], axis=1)
    r = r0 @ rotations_from_vectors(drift)
    t = rng.uniform(-0.5, 0.5, 3) + 0.3 * np.stack([smooth(rng, s) for _ in range(3)], axis=1)
    poses = poses_from(r, t)
    in_tool = tail + length[:, None] * direction
    anchors = np.einsum("nij,nj->ni", r, in_tool) + t
    return poses, anchors, tail, normal, u, beta


@pytest.mark.parametrize("planar", [True, False])
def test_random_paths_match_the_numpy_reference(planar):
    rng = np.random.default_rng(20240 + planar)
    compared = 0
    for _ in range(150):
        poses, anchors, tail, normal, u, beta = random_path(rng, 400, planar)
        got = angle_accumulation(poses, anchors, tail, normal, u, beta)
        want = reference(poses, anchors, tail, normal, u, beta)
        np.testing.assert_allclose(got.bending, want["bending"], atol=1e-7)
        np.testing.assert_allclose(got.phi, want["phi"], atol=1e-7)
        # Φ stays φ plus whole turns, and A_cc is the sum of its terms.
        turns = (got.phi_unwrapped - got.phi) / TWO_PI
        np.testing.assert_allclose(turns, np.round(turns), atol=1e-9)
        np.testing.assert_allclose(got.acc, got.acc_ee + got.acc_tool, atol=1e-15)
        # Bisection is triggered exactly where the reference sees a step of pi/2 or more.
        assert got.subdivisions == want["sparse"]
        assert got.subdivisions == 0
        compared += 1
        for key in ("phi_unwrapped", "acc", "acc_ee", "acc_tool"):
            np.testing.assert_allclose(getattr(got, key), want[key], atol=1e-6, err_msg=key)
    # Dense states need no bisection, in or out of the (υ, u) plane; out of
    # it, φ's sign flips where the cable crosses α·u = 0 sideways, and the
    # crossing rule keeps Φ from taking those flips as winding.
    assert compared == 150


# -- (g): errors -----------------------------------------------------------

def test_argument_errors_name_the_argument():
    poses, anchors, _ = anchor_circle(1.0, 4)
    ok = dict(tool_poses=poses, anchors=anchors, tail=TAIL, tail_normal=NORMAL, side_axis=U, beta=0.5)

    def fails(match, **change):
        with pytest.raises(ValueError, match=match):
            angle_accumulation(**{**ok, **change})

    fails(r"tool_poses: expected shape \(N, 4, 4\)", tool_poses=poses[:, :3])
    fails(r"anchors: expected shape \(4, 3\), one per tool pose", anchors=anchors[:3])
    fails(r"anchors: expected shape", anchors=anchors[:, :2])
    fails(r"tail: expected shape \(3,\)", tail=[0.0, 0.0])
    bad = poses.copy()
    bad[2, 0, 1] = np.nan
    fails(r"tool_poses\[2\]: not a rigid transform: contains NaN", tool_poses=bad)
    bad = poses.copy()
    bad[1, :3, :3] *= 1.1
    fails(r"tool_poses\[1\]: not a rigid transform: rotation part is not orthonormal", tool_poses=bad)
    bad = poses.copy()
    bad[0, 3, 0] = 0.2
    fails(r"tool_poses\[0\]: not a rigid transform: bottom row", tool_poses=bad)
    fails(r"tool_poses: expected an \(N, 4, 4\) array", tool_poses=poses.astype(complex))
    bad = anchors.copy()
    bad[3, 1] = np.inf
    fails(r"anchors\[3\]: contains NaN or inf", anchors=bad)
    fails(r"tail_normal: contains NaN", tail_normal=[np.nan, 0.0, 0.0])
    fails(r"beta: must be finite", beta=float("nan"))
    fails(r"beta: must be in \(0, pi/2\]", beta=0.0)
    fails(r"beta: must be in \(0, pi/2\]", beta=2.0)
    fails(r"side_axis: must be a nonzero vector", side_axis=[0.0, 0.0, 0.0])
    fails(r"side_axis: must be perpendicular to tail_normal", side_axis=[0.5, 0.0, -1.0])
    fails(r"tail_normal: must be a nonzero vector", tail_normal=[0.0, 0.0, 0.0])
    fails(r"max_depth: expected an integer", max_depth=-1)
    fails(r"tail: expected 3 numbers", tail="abc")
    on_tail = anchors.copy()
    on_tail[1] = SOME_POSE[:3, :3] @ TAIL + SOME_POSE[:3, 3]
    fails(r"anchors\[1\]: coincides with the tail point of tool_poses\[1\]", anchors=on_tail)
    # Unit vectors are normalised, not required: a scaled υ and u change nothing.
    scaled = angle_accumulation(**{**ok, "tail_normal": 3 * NORMAL, "side_axis": 0.2 * U})
    np.testing.assert_allclose(scaled.acc, angle_accumulation(**ok).acc, atol=1e-12)
    empty = angle_accumulation(np.zeros((0, 4, 4)), np.zeros((0, 3)), TAIL, NORMAL, U, 0.5)
    assert len(empty) == 0 and empty.max_acc == 0.0


def test_side_axis_and_its_errors():
    # A handle below the tool: the TCP 0.08 under the tail-to-tip axis.
    handle = np.eye(4)
    handle[:3, 3] = [0.02, 0.0, 0.08]  # the tool origin in the TCP frame: the TCP at tool (-0.02, 0, -0.08)
    np.testing.assert_allclose(side_axis(handle, TAIL, NORMAL), [0.0, 0.0, -1.0], atol=1e-12)
    # The same grasp with the tool turned by a about its own axis in the hand.
    a = 0.5
    turned = handle @ poses_from(rotation([1.0, 0.0, 0.0], a), [[0.0, 0.0, 0.0]])[0]
    u = side_axis(turned, TAIL, NORMAL)
    np.testing.assert_allclose(u, [0.0, -np.sin(a), -np.cos(a)], atol=1e-12)
    # A centred grasp across the round tool: the TCP is on the tail axis.
    with pytest.raises(ValueError, match=r"tool_in_tcp: the TCP lies on the tail axis.*pass hand_point"):
        side_axis(np.eye(4), TAIL, NORMAL)
    np.testing.assert_allclose(side_axis(np.eye(4), TAIL, NORMAL, hand_point=[0.0, 0.0, -0.145]),
                               [0.0, 0.0, -1.0], atol=1e-12)
    with pytest.raises(ValueError, match=r"tool_in_tcp: hand_point .* lies on the tail axis"):
        side_axis(np.eye(4), TAIL, NORMAL, hand_point=[0.3, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"tool_in_tcp: not a rigid transform"):
        side_axis(np.diag([1.0, 1.0, 2.0, 1.0]), TAIL, NORMAL)
    with pytest.raises(ValueError, match=r"hand_point: contains NaN"):
        side_axis(np.eye(4), TAIL, NORMAL, hand_point=[np.nan, 0.0, 0.0])


# -- (h): β from the NEXTAGE gripper -------------------------------------

def grasp_at(x):
    """tool_in_tcp of the side grasp of the default tool with the TCP at
    tool x = `x`: tool x along TCP x, the jaws closing along TCP y across
    the cylinder, the hand above along −z_TCP."""
    g = np.eye(4)
    g[0, 3] = -x
    return g


def test_nextage_gripper_grasp_angle(nextage):
    centre = grasp_angle(nextage, "right", grasp_at(0.0), TAIL, NORMAL)
    further = grasp_angle(nextage, "right", grasp_at(0.05), TAIL, NORMAL)
    assert 0.0 < centre <= np.pi / 2 and further >= centre
    # Grasped at the middle the whole gripper is on the tool's side of T:
    # the cable bends 90 degrees before it could reach it.
    assert centre == np.pi / 2
    # Near the tail the gripper overhangs it, and β shrinks as the grasp
    # moves towards the tail.
    near = [grasp_angle(nextage, "right", grasp_at(x), TAIL, NORMAL) for x in (-0.10, -0.09, -0.08)]
    assert near[0] < near[1] < near[2] < np.pi / 2
    # The gripper body's bottom face (TCP z = -0.045, TCP x up to -0.03) sets it at x = -0.10.
    assert near[0] == pytest.approx(math.atan2(0.045, 0.02), abs=math.radians(0.2))
    dense = grasp_angle(nextage, "right", grasp_at(-0.10), TAIL, NORMAL, points_per_shape=3000)
    assert abs(dense - near[0]) < math.radians(0.2)
    left = grasp_angle(nextage, "left", grasp_at(-0.10), TAIL, NORMAL)
    assert left == pytest.approx(near[0], abs=1e-9)


def test_gripper_points_are_the_open_gripper_in_the_tool_frame(nextage):
    points = gripper_points(nextage, "right", np.eye(4))
    assert points.ndim == 2 and 500 < len(points) < 2000
    # Fingers open to the stroke (jaw faces at +-0.0425 on TCP y), body up to the flange.
    assert points[:, 1].max() == pytest.approx(0.0525, abs=1e-6)
    assert points[:, 2].min() == pytest.approx(-0.145, abs=1e-6)
    moved = gripper_points(nextage, "right", grasp_at(0.05))
    np.testing.assert_allclose(moved, points + [0.05, 0.0, 0.0], atol=1e-12)
    with pytest.raises(ValueError, match="arm"):
        grasp_angle(nextage, "middle", np.eye(4), TAIL, NORMAL)
    with pytest.raises(ValueError, match="points_per_shape"):
        gripper_points(nextage, "right", np.eye(4), points_per_shape=2)
    with pytest.raises(ValueError, match=r"tool_in_tcp: expected shape \(4, 4\)"):
        grasp_angle(nextage, "right", np.eye(3), TAIL, NORMAL)
