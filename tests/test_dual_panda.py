"""The dual_panda robot: two Panda arms from pybullet_data assembled at load
time (tetherplan.robot_builders) and its description; FK against PyBullet
and the NumPy URDF walk, IK round trips on the 7-DoF arms, the home
configuration and the URDF cache."""

import itertools
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import tetherplan as tp
from conftest import random_configurations
from tetherplan.model import builders as robot_builders
from tetherplan.verify.urdf_fk import UrdfReference

pybullet = pytest.importorskip("pybullet")
pytest.importorskip("pybullet_data")

ARMS = ("right", "left")
POSITION_TOLERANCE = 1e-5
ROTATION_TOLERANCE = 1e-4


@pytest.fixture(scope="module")
def panda(tmp_path_factory):
    # Build into a private cache so the tests neither use nor leave a file in ~/.cache.
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TETHERPLAN_CACHE", str(tmp_path_factory.mktemp("cache")))
        yield tp.Robot.load("dual_panda")


@pytest.fixture(scope="module")
def bullet(panda):
    client = pybullet.connect(pybullet.DIRECT)
    body = pybullet.loadURDF(panda.urdf_path, [0, 0, 0], [0, 0, 0, 1], useFixedBase=True,
                             physicsClientId=client)
    joints, links = {}, {-1: "BASE"}
    for i in range(pybullet.getNumJoints(body, physicsClientId=client)):
        info = pybullet.getJointInfo(body, i, physicsClientId=client)
        joints[info[1].decode()] = i
        links[i] = info[12].decode()
    yield client, body, joints, links
    pybullet.disconnect(client)


def bullet_pose(client, body, index):
    state = pybullet.getLinkState(body, index, computeForwardKinematics=True, physicsClientId=client)
    pose = np.eye(4)
    pose[:3, :3] = np.reshape(pybullet.getMatrixFromQuaternion(state[5]), (3, 3))
    pose[:3, 3] = state[4]
    return pose


def set_bullet(client, body, joints, robot, q_by_arm):
    """Every movable joint as the core sees it (fingers included)."""
    for name, value in zip(robot.core.movable_joint_names(), robot.full_configuration(q_by_arm)):
        pybullet.resetJointState(body, joints[name], value, physicsClientId=client)


def rotation_error(a, b):
    c = np.clip((np.trace(a[:3, :3].T @ b[:3, :3]) - 1.0) / 2.0, -1.0, 1.0)
    return float(np.arccos(c))


# -- the description ----------------------------------------------------------

def test_arms_chains_and_limits(panda):
    assert panda.name == "dual_panda"
    assert panda.arms == ARMS
    for arm in ARMS:
        assert panda.dof(arm) == 7
        assert panda.joint_names(arm) == [f"{arm}_panda_joint{i}" for i in range(1, 8)]
        assert panda.tcp_link(arm) == f"{arm}_panda_grasptarget"
        lo, hi = panda.limits(arm)
        ulo, uhi = panda.urdf_limits(arm)
        np.testing.assert_allclose(lo, ulo + 0.0872664626, atol=1e-12)
        np.testing.assert_allclose(hi, uhi - 0.0872664626, atol=1e-12)
        assert panda.gripper(arm).stroke == pytest.approx(0.08)


def test_assembled_urdf_is_self_contained(panda):
    root = ET.parse(panda.urdf_path).getroot()
    meshes = [m.get("filename") for m in root.iter("mesh")]
    assert meshes and all(Path(f).is_absolute() and Path(f).is_file() for f in meshes)
    names = [e.get("name") for e in root if e.tag in ("link", "joint")]
    assert len(names) == len(set(names))
    panda_names = [n for n in names if "panda" in n]
    assert all(n.startswith(("right_panda_", "left_panda_")) for n in panda_names)
    # the root: BASE at the floor origin, with its inertial frame there too
    base = root.find("link[@name='BASE']")
    assert base.find("inertial/origin").get("xyz").split() == ["0", "0", "0"]


def test_tcp_convention(panda):
    """TCP z = approach (panda_hand z), y = jaw opening (the finger joints'
    axis), origin 0.105 beyond the flange along the approach."""
    for arm in ARMS:
        q = random_configurations(panda, arm, 1, seed=5)[0]
        poses = panda.link_poses({arm: q})
        tcp, hand, flange = poses[f"{arm}_panda_grasptarget"], poses[f"{arm}_panda_hand"], poses[f"{arm}_panda_link8"]
        np.testing.assert_allclose(tcp, panda.fk(arm, q), atol=1e-12)
        np.testing.assert_allclose(tcp[:3, :3], hand[:3, :3], atol=1e-12)
        np.testing.assert_allclose(tcp[:3, 3], flange[:3, 3] + 0.105 * flange[:3, 2], atol=1e-12)
        assert panda.gripper(arm).tcp_from_flange == pytest.approx(0.105)
        finger = poses[f"{arm}_panda_leftfinger"][:3, 3] - poses[f"{arm}_panda_rightfinger"][:3, 3]
        np.testing.assert_allclose(finger / np.linalg.norm(finger), tcp[:3, 1], atol=1e-9)


def test_torso_clears_the_table_and_bases_are_mounted(panda, bullet):
    client, body, _, links = bullet
    torso = next(i for i, n in links.items() if n == "TORSO")
    (x0, _, _), (x1, _, _) = pybullet.getAABB(body, torso, physicsClientId=client)
    assert x1 < 0.17
    poses = panda.link_poses()
    right, left = poses["right_panda_link0"][:3, 3], poses["left_panda_link0"][:3, 3]
    assert right[1] < 0 < left[1]
    assert 0.9 <= right[2] <= 1.05 and 0.9 <= left[2] <= 1.05


def test_home_is_collision_free_and_over_the_table(panda, bullet):
    client, body, joints, links = bullet
    set_bullet(client, body, joints, panda, {})
    fingers = [joints[j] for arm in ARMS for j in panda.gripper(arm).joints]
    assert all(pybullet.getJointState(body, j, physicsClientId=client)[0] == pytest.approx(0.04)
               for j in fingers)
    parent = {i: pybullet.getJointInfo(body, i, physicsClientId=client)[16] for i in links if i >= 0}

    def with_geometry(i):  # links without shapes (panda_link8) join their parent
        while i >= 0 and not pybullet.getCollisionShapeData(body, i, physicsClientId=client):
            i = parent[i]
        return i

    adjacent = {frozenset((with_geometry(i), with_geometry(parent[i]))) for i in parent}
    nearest = np.inf
    for a, b in itertools.combinations(links, 2):
        if frozenset((a, b)) in adjacent or with_geometry(a) != a or with_geometry(b) != b:
            continue
        points = pybullet.getClosestPoints(body, body, 0.05, a, b, physicsClientId=client)
        nearest = min([nearest] + [p[8] for p in points])
    assert nearest > 0.01, nearest  # measured 0.0195 (link5-link7, as at the Panda's own ready pose)
    for arm in ARMS:
        pose = panda.fk(arm, panda.home(arm))
        assert 0.19 < pose[0, 3] < 0.79 and abs(pose[1, 3]) < 0.45 and pose[2, 3] > 0.897 + 0.2


# -- FK -------------------------------------------------------------------------

@pytest.mark.parametrize("arm", ARMS)
def test_tcp_pose_matches_pybullet(panda, bullet, arm):
    client, body, joints, links = bullet
    tcp = next(i for i, n in links.items() if n == panda.tcp_link(arm))
    qs = random_configurations(panda, arm, 200, seed=41 if arm == "right" else 42)
    ours = panda.fk_batch(arm, qs)
    worst_p = worst_r = 0.0
    for q, pose in zip(qs, ours):
        set_bullet(client, body, joints, panda, {arm: q})
        expected = bullet_pose(client, body, tcp)
        worst_p = max(worst_p, np.abs(pose[:3, 3] - expected[:3, 3]).max())
        worst_r = max(worst_r, np.abs(pose[:3, :3] - expected[:3, :3]).max())
    # Single-precision PyBullet: measured worst about 1.2e-7 m and 4e-7 in R.
    assert worst_p < 2e-6, worst_p
    assert worst_r < 2e-6, worst_r


def test_every_link_pose_matches_pybullet(panda, bullet):
    client, body, joints, links = bullet
    for trial in range(10):
        q_by_arm = {arm: random_configurations(panda, arm, 1, seed=300 + trial)[0] for arm in ARMS}
        set_bullet(client, body, joints, panda, q_by_arm)
        poses = panda.link_poses(q_by_arm)
        for index, link in links.items():
            if index >= 0:
                np.testing.assert_allclose(poses[link], bullet_pose(client, body, index),
                                           rtol=0, atol=2e-6, err_msg=link)


@pytest.mark.parametrize("arm", ARMS)
def test_tcp_pose_matches_numpy_urdf_reference(panda, arm):
    reference = UrdfReference(panda.urdf_path)
    names = panda.core.movable_joint_names()
    qs = random_configurations(panda, arm, 200, seed=43 if arm == "right" else 44)
    for q, pose in zip(qs, panda.fk_batch(arm, qs)):
        values = dict(zip(names, panda.full_configuration({arm: q})))
        np.testing.assert_allclose(pose, reference.link_pose(panda.tcp_link(arm), values),
                                   rtol=0, atol=1e-9)


def test_jacobian_matches_finite_differences(panda):
    q = random_configurations(panda, "left", 1, seed=9)[0]
    jac = panda.jacobian("left", q)
    assert jac.shape == (6, 7)
    h = 1e-6
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = h
        plus, minus = panda.fk("left", q + dq), panda.fk("left", q - dq)
        np.testing.assert_allclose(jac[:3, j], (plus[:3, 3] - minus[:3, 3]) / (2 * h), atol=1e-7)
        w = (plus[:3, :3] - minus[:3, :3]) / (2 * h) @ panda.fk("left", q)[:3, :3].T
        np.testing.assert_allclose(jac[3:, j], [w[2, 1], w[0, 2], w[1, 0]], atol=1e-7)


def test_arms_are_mirror_images(panda):
    """The left mount mirrors the right through the xz plane. The Panda is not
    its own mirror image, but (-q1, q2, -q3, q4, -q5, q6, pi/2 - q7) reaches
    the mirrored pose with the hand's y axis flipped (pi/2: the hand sits at
    -45 deg on the flange); the homes are such a pair."""
    flip, offset = np.array([-1, 1, -1, 1, -1, 1, -1]), np.array([0, 0, 0, 0, 0, 0, np.pi / 2])
    mirror = np.diag([1.0, -1.0, 1.0, 1.0])
    for q in random_configurations(panda, "right", 50, seed=31):
        np.testing.assert_allclose(panda.fk("left", q * flip + offset),
                                   mirror @ panda.fk("right", q) @ mirror, atol=1e-9)
    np.testing.assert_allclose(panda.home("left"), panda.home("right") * flip + offset, atol=1e-4)


# -- IK -------------------------------------------------------------------------

@pytest.mark.parametrize("arm", ARMS)
def test_ik_round_trip_success_rate(panda, arm):
    qs = random_configurations(panda, arm, 500, seed=51 if arm == "right" else 52)
    targets = panda.fk_batch(arm, qs)
    solutions = panda.ik_batch(arm, targets, rng_seed=3)
    solved = ~np.isnan(solutions).any(axis=1)
    assert solved.mean() >= 0.99, f"{arm}: {solved.sum()} / {len(qs)} solved"
    lo, hi = panda.limits(arm)
    good = solutions[solved]
    assert np.all(good >= lo) and np.all(good <= hi)
    for pose, target in zip(panda.fk_batch(arm, good), targets[solved]):
        assert np.linalg.norm(pose[:3, 3] - target[:3, 3]) <= POSITION_TOLERANCE
        assert rotation_error(pose, target) <= ROTATION_TOLERANCE


def test_ik_batch_is_deterministic(panda):
    targets = panda.fk_batch("left", random_configurations(panda, "left", 20, seed=61))
    batch = panda.ik_batch("left", targets, rng_seed=8)
    np.testing.assert_array_equal(batch, panda.ik_batch("left", targets, rng_seed=8))
    np.testing.assert_array_equal(batch[:1], panda.ik_batch("left", targets[:1], rng_seed=8))


def test_ik_from_home_seed_stays_near_home(panda):
    for arm in ARMS:
        home = panda.home(arm)
        target = panda.fk(arm, home)
        target[2, 3] += 0.02
        q = panda.ik(arm, target, seed=home)
        assert q is not None and np.linalg.norm(q - home) < 0.2


# -- the URDF cache -------------------------------------------------------------

def test_cache_reuses_and_rebuilds(tmp_path, monkeypatch):
    monkeypatch.setenv("TETHERPLAN_CACHE", str(tmp_path))
    first = tp.Robot.load("dual_panda").urdf_path
    path = Path(first)
    assert path.parent == tmp_path and path.name.startswith("dual_panda-")
    stamp = path.stat().st_mtime_ns, path.stat().st_ino
    assert tp.Robot.load("dual_panda").urdf_path == first
    assert (path.stat().st_mtime_ns, path.stat().st_ino) == stamp  # not rewritten
    path.unlink()
    assert tp.Robot.load("dual_panda").urdf_path == first
    assert path.is_file()
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary files left


def test_unknown_builder(tmp_path):
    with pytest.raises(KeyError, match="unknown URDF builder 'nope'.*dual_panda"):
        robot_builders.build_urdf("nope", tmp_path)
    description = tmp_path / "robot.yaml"
    description.write_text("name: x\nurdf_builder: nope\narms: {}\nhome: {}\n")
    with pytest.raises(tp.TaskError, match=r"urdf_builder: .*unknown URDF builder 'nope'"):
        tp.Robot.load(description)
