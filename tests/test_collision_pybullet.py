"""Collision answers of the core against PyBullet's closest-point distances
on the same URDF and boxes. Wherever PyBullet's distance is more than 5 mm
from zero, the two must agree on contact / no contact."""

import numpy as np
import pytest

import tetherplan as tp
from conftest import random_configurations

pybullet = pytest.importorskip("pybullet")

MARGIN = 0.005
BOXES = {
    "box_a": ([0.40, -0.20, 1.05], [0.10, 0.16, 0.30], 0.3),
    "box_b": ([0.35, 0.22, 1.20], [0.20, 0.08, 0.12], -0.6),
}


@pytest.fixture(scope="module")
def world(nextage):
    scene = tp.Scene(nextage)
    for name, (center, size, yaw) in BOXES.items():
        scene.add_box(name, center, size, yaw=yaw)
    client = pybullet.connect(pybullet.DIRECT)
    robot = pybullet.loadURDF(nextage.urdf_path, useFixedBase=True,
                              flags=pybullet.URDF_USE_IMPLICIT_CYLINDER, physicsClientId=client)
    obstacles = {}
    table = ([0.49, 0.0, 0.882], [0.60, 0.90, 0.03], 0.0)
    for name, (center, size, yaw) in {"table": table, **BOXES}.items():
        shape = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=np.array(size) / 2,
                                              physicsClientId=client)
        obstacles[name] = pybullet.createMultiBody(
            0, shape, basePosition=center,
            baseOrientation=pybullet.getQuaternionFromEuler([0, 0, yaw]), physicsClientId=client)
    joints, links = {}, {pybullet.getBodyInfo(robot, physicsClientId=client)[0].decode(): -1}
    for i in range(pybullet.getNumJoints(robot, physicsClientId=client)):
        info = pybullet.getJointInfo(robot, i, physicsClientId=client)
        joints[info[1].decode()] = i
        links[info[12].decode()] = i
    yield scene, client, robot, obstacles, joints, links
    pybullet.disconnect(client)


def set_configuration(client, robot, joints, nextage, q_by_arm):
    names = nextage.core.movable_joint_names()
    for name, value in zip(names, nextage.full_configuration(q_by_arm)):
        pybullet.resetJointState(robot, joints[name], value, physicsClientId=client)
    pybullet.performCollisionDetection(physicsClientId=client)


def closest(client, a, b, link_a=None, link_b=None, reach=0.05):
    kwargs = {}
    if link_a is not None:
        kwargs["linkIndexA"] = link_a
    if link_b is not None:
        kwargs["linkIndexB"] = link_b
    points = pybullet.getClosestPoints(a, b, reach, physicsClientId=client, **kwargs)
    return points


def test_robot_against_obstacles_agrees_with_pybullet(nextage, world):
    scene, client, robot, obstacles, joints, links = world
    geometry_links = {e.link for e in nextage.core.collision_elements()}
    decided = agreed = hits = 0
    for trial in range(300):
        q = {arm: random_configurations(nextage, arm, 1, seed=1000 + 2 * trial + k)[0]
             for k, arm in enumerate(nextage.arms)}
        set_configuration(client, robot, joints, nextage, q)
        ours = set(scene.collisions(q["right"], q["left"]))
        for name, body in obstacles.items():
            distance = {link: np.inf for link in geometry_links}
            for point in closest(client, robot, body):
                link = next(l for l, i in links.items() if i == point[3])
                distance[link] = min(distance[link], point[8])
            for link, d in distance.items():
                if abs(d) <= MARGIN:
                    continue
                decided += 1
                hit = tuple(sorted((link, name))) in ours
                assert hit == (d < 0), (link, name, d, q)
                agreed += 1
                hits += hit
    assert decided > 1000 and agreed == decided
    assert hits > 20  # contacts really occur in the sample


def test_self_collisions_agree_with_pybullet(nextage, world):
    scene, client, robot, obstacles, joints, links = world
    geometry_links = sorted({e.link for e in nextage.core.collision_elements()})
    allowed = set(nextage.allowed_collisions())
    pairs = [(a, b) for i, a in enumerate(geometry_links) for b in geometry_links[i + 1:]
             if (a, b) not in allowed]
    contacts = 0
    for trial in range(60):
        q = {arm: random_configurations(nextage, arm, 1, seed=5000 + 2 * trial + k)[0]
             for k, arm in enumerate(nextage.arms)}
        set_configuration(client, robot, joints, nextage, q)
        ours = set(scene.collisions(q["right"], q["left"]))
        for a, b in pairs:
            points = closest(client, robot, robot, links[a], links[b])
            d = min((p[8] for p in points), default=np.inf)
            if abs(d) <= MARGIN:
                continue
            assert ((a, b) in ours) == (d < 0), (a, b, d)
            contacts += d < 0
    assert contacts > 20  # the sample really exercises self-contact
