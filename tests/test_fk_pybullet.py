"""FK of the C++ core against two independent readings of the same URDF:
PyBullet, and a plain NumPy walk of the URDF XML (tetherplan/urdf_fk.py).

PyBullet's PyPI build computes link states in single precision (btScalar is
float: getLinkState returns float32-rounded quaternions), so it can confirm
the kinematics only to about 1e-7; the NumPy reference, in double precision,
holds the core to 1e-9."""

import numpy as np
import pytest

from conftest import random_configurations
from tetherplan.verify.urdf_fk import UrdfReference

pybullet = pytest.importorskip("pybullet")


@pytest.fixture(scope="module")
def bullet(nextage):
    client = pybullet.connect(pybullet.DIRECT)
    body = pybullet.loadURDF(nextage.urdf_path, [0, 0, 0], [0, 0, 0, 1], useFixedBase=True,
                             physicsClientId=client)
    joints, links = {}, {}
    for i in range(pybullet.getNumJoints(body, physicsClientId=client)):
        info = pybullet.getJointInfo(body, i, physicsClientId=client)
        joints[info[1].decode()] = i
        links[info[12].decode()] = i
    yield client, body, joints, links
    pybullet.disconnect(client)


def bullet_link_pose(client, body, link_index):
    state = pybullet.getLinkState(body, link_index, computeForwardKinematics=True,
                                  physicsClientId=client)
    pose = np.eye(4)
    pose[:3, :3] = np.reshape(pybullet.getMatrixFromQuaternion(state[5]), (3, 3))
    pose[:3, 3] = state[4]
    return pose


def set_bullet_configuration(client, body, joints, robot, q_by_arm):
    names = robot.core.movable_joint_names()
    for name, value in zip(names, robot.full_configuration(q_by_arm)):
        pybullet.resetJointState(body, joints[name], value, physicsClientId=client)


@pytest.mark.parametrize("arm", ["right", "left"])
def test_tcp_pose_matches_pybullet(nextage, bullet, arm):
    client, body, joints, links = bullet
    qs = random_configurations(nextage, arm, 300, seed=1 if arm == "right" else 2)
    ours = nextage.fk_batch(arm, qs)
    worst_p = worst_r = 0.0
    for q, pose in zip(qs, ours):
        set_bullet_configuration(client, body, joints, nextage, {arm: q})
        expected = bullet_link_pose(client, body, links[nextage.tcp_link(arm)])
        worst_p = max(worst_p, np.abs(pose[:3, 3] - expected[:3, 3]).max())
        worst_r = max(worst_r, np.abs(pose[:3, :3] - expected[:3, :3]).max())
        np.testing.assert_allclose(nextage.fk(arm, q), pose, rtol=0, atol=1e-15)
    # Single-precision PyBullet: measured worst about 6e-8 m and 3e-7 in R.
    assert worst_p < 1e-6, worst_p
    assert worst_r < 2e-6, worst_r


def test_every_link_pose_matches_pybullet(nextage, bullet):
    client, body, joints, links = bullet
    for trial in range(40):
        q_by_arm = {arm: random_configurations(nextage, arm, 1, seed=100 + trial)[0]
                    for arm in nextage.arms}
        set_bullet_configuration(client, body, joints, nextage, q_by_arm)
        poses = nextage.link_poses(q_by_arm)
        for link, index in links.items():
            np.testing.assert_allclose(poses[link], bullet_link_pose(client, body, index),
                                       rtol=0, atol=2e-6, err_msg=link)


@pytest.mark.parametrize("arm", ["right", "left"])
def test_tcp_pose_matches_numpy_urdf_reference(nextage, arm):
    reference = UrdfReference(nextage.urdf_path)
    qs = random_configurations(nextage, arm, 300, seed=3 if arm == "right" else 4)
    ours = nextage.fk_batch(arm, qs)
    fixed = nextage.fixed_joints
    for q, pose in zip(qs, ours):
        values = {**fixed, **dict(zip(nextage.joint_names(arm), q))}
        expected = reference.link_pose(nextage.tcp_link(arm), values)
        np.testing.assert_allclose(pose, expected, rtol=0, atol=1e-9)


def test_every_link_pose_matches_numpy_urdf_reference(nextage):
    reference = UrdfReference(nextage.urdf_path)
    names = nextage.core.movable_joint_names()
    for trial in range(20):
        q_by_arm = {arm: random_configurations(nextage, arm, 1, seed=200 + trial)[0]
                    for arm in nextage.arms}
        values = dict(zip(names, nextage.full_configuration(q_by_arm)))
        for link, pose in nextage.link_poses(q_by_arm).items():
            np.testing.assert_allclose(pose, reference.link_pose(link, values), rtol=0, atol=1e-9,
                                       err_msg=link)


def test_jacobian_matches_finite_differences(nextage):
    q = random_configurations(nextage, "right", 1, seed=9)[0]
    jac = nextage.jacobian("right", q)
    h = 1e-6
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = h
        plus, minus = nextage.fk("right", q + dq), nextage.fk("right", q - dq)
        np.testing.assert_allclose(jac[:3, j], (plus[:3, 3] - minus[:3, 3]) / (2 * h), atol=1e-7)
        # angular velocity from the skew part of dR R^T
        w = (plus[:3, :3] - minus[:3, :3]) / (2 * h) @ nextage.fk("right", q)[:3, :3].T
        np.testing.assert_allclose(jac[3:, j], [w[2, 1], w[0, 2], w[1, 0]], atol=1e-7)
