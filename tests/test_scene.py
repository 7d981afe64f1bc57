"""Scene behaviour: the work cell, attached objects, the cable, batch checks."""

import numpy as np
import pytest

import tetherplan as tp
from conftest import random_configurations


@pytest.fixture
def scene(nextage):
    return tp.Scene(nextage)


def home(robot):
    return robot.home("right"), robot.home("left")


def test_home_is_collision_free(nextage, scene):
    assert scene.is_valid(*home(nextage))
    assert scene.collisions(*home(nextage)) == []
    d = scene.distance(*home(nextage))
    assert d.distance > 0.005 and not d.in_collision
    assert np.linalg.norm(d.points[0] - d.points[1]) == pytest.approx(d.distance, abs=1e-6)


def test_box_on_the_hand_is_named(nextage, scene):
    tcp = nextage.fk("right", nextage.home("right"))[:3, 3]
    scene.add_box("crate", tcp, [0.12, 0.12, 0.12])  # wider than the open jaws
    pairs = scene.collisions(*home(nextage))
    assert ("RARM_FINGER_L", "crate") in pairs or ("RARM_FINGER_R", "crate") in pairs
    assert not scene.is_valid(*home(nextage))
    assert scene.distance(*home(nextage)).in_collision
    scene.remove("crate")
    assert scene.is_valid(*home(nextage))


def test_attached_object_moves_with_the_hand(nextage, scene):
    qr, ql = home(nextage)
    tool = [{"kind": "cylinder", "dims": [0.022, 0.22, 0]}]
    grasp = np.eye(4)  # tool centre at the TCP, axis along the approach
    start = nextage.fk("right", qr) @ grasp
    scene.add_object("tool", tool, start)
    # Free and overlapping the fingers: a collision.
    assert any("tool" in p for p in scene.collisions(qr, ql))
    scene.attach("tool", "right", grasp)
    assert scene.is_valid(qr, ql)  # the fingers holding it are touch links
    # Lower the hand to the table: the tool, not the hand, hits it first.
    lowered = nextage.fk("right", qr)
    lowered[2, 3] = 0.897 + 0.03
    q_low = nextage.ik("right", lowered, seed=qr)
    assert q_low is not None
    assert ("table", "tool") in scene.collisions(q_low, ql)
    scene.detach("tool", {"right": qr, "left": ql})
    assert any("tool" in p for p in scene.collisions(qr, ql))


def test_cable_against_obstacles_with_tail_trim_and_ignores(nextage, scene):
    qr, ql = home(nextage)
    scene.add_box("post", [0.45, 0.0, 1.5], [0.05, 0.05, 0.05])
    through = np.array([[0.45, 0.0, 1.40], [0.45, 0.0, 1.80]])
    assert ("cable", "post") in scene.collisions(qr, ql, cable=through)
    # The first 3 cm from the tail point are not checked.
    starts_inside = np.array([[0.45, 0.0, 1.49], [0.45, 0.0, 1.40]])
    assert scene.is_valid(qr, ql, cable=starts_inside)
    scene.set_cable(radius=0.004, tail_trim=0.0)
    assert not scene.is_valid(qr, ql, cable=starts_inside)
    scene.set_cable(ignore=["post"])
    assert scene.is_valid(qr, ql, cable=through)
    clear = np.array([[0.45, 0.2, 1.40], [0.45, 0.2, 1.80]])
    scene.set_cable()
    assert scene.is_valid(qr, ql, cable=clear)


def test_cable_through_the_robot_is_caught(nextage, scene):
    qr, ql = home(nextage)
    wrist = nextage.link_poses({"right": qr, "left": ql})["RARM_JOINT4_Link"][:3, 3]
    cable = np.array([wrist + [0.0, 0.0, 0.2], wrist + [0.0, 0.0, -0.2]])
    pairs = scene.collisions(qr, ql, cable=cable)
    assert any("cable" in p and any(name.startswith("RARM_") for name in p) for p in pairs), pairs


def test_check_path_matches_single_checks(nextage, scene):
    qr = random_configurations(nextage, "right", 200, seed=8)
    ql = np.repeat(nextage.home("left")[None], 200, axis=0)
    cables = np.stack([np.array([[0.3, -0.1, 1.1], [0.45, 0.0, 1.8]])] * 200)
    ok, pairs = scene.check_path(qr, ql, cables)
    assert 0 < ok.sum() < len(ok)
    for i in range(len(ok)):
        assert ok[i] == scene.is_valid(qr[i], ql[i], cable=cables[i])
        assert sorted(pairs[i]) == sorted(scene.collisions(qr[i], ql[i], cable=cables[i]))


def test_mesh_obstacle_agrees_with_box(nextage):
    trimesh = pytest.importorskip("trimesh")
    box_scene, mesh_scene = tp.Scene(nextage), tp.Scene(nextage)
    center, size = [0.42, -0.25, 1.05], [0.12, 0.2, 0.25]
    box_scene.add_box("obstacle", center, size)
    mesh = trimesh.creation.box(extents=size)
    pose = np.eye(4)
    pose[:3, 3] = center
    mesh_scene.add_mesh("obstacle", (mesh.vertices, mesh.faces), pose=pose, convex=True)
    qr = random_configurations(nextage, "right", 300, seed=12)
    ql = np.repeat(nextage.home("left")[None], 300, axis=0)
    a, _ = box_scene.check_path(qr, ql)
    b, _ = mesh_scene.check_path(qr, ql)
    assert (a != b).sum() == 0 and (~a).sum() > 10


def test_mesh_file_obstacle(nextage, tmp_path):
    trimesh = pytest.importorskip("trimesh")
    path = tmp_path / "wedge.stl"
    trimesh.creation.box(extents=[0.1, 0.1, 0.1]).export(path)
    scene = tp.Scene(nextage)
    tcp = nextage.fk("right", nextage.home("right"))
    scene.add_mesh("wedge", path, pose=tcp)
    assert not scene.is_valid(*home(nextage))
    with pytest.raises(tp.TaskError, match=r"missing.stl: mesh file not found"):
        scene.add_mesh("ghost", tmp_path / "missing.stl")


def test_bad_scene_arguments(nextage, scene):
    qr, ql = home(nextage)
    with pytest.raises(ValueError, match=r"q_right: expected shape \(6,\)"):
        scene.is_valid(qr[:5], ql)
    with pytest.raises(ValueError, match=r"q_left: contains NaN"):
        scene.collisions(qr, ql * np.nan)
    with pytest.raises(ValueError, match=r"cable: expected an \(K >= 2, 3\) polyline"):
        scene.is_valid(qr, ql, cable=[[0, 0, 1]])
    with pytest.raises(ValueError, match=r"size: every side must be positive"):
        scene.add_box("flat", [0, 0, 0], [0.1, 0.0, 0.1])
    with pytest.raises(ValueError, match=r"an object named 'table' already exists"):
        scene.add_box("table", [0, 0, 0], [0.1, 0.1, 0.1])
    with pytest.raises(ValueError, match=r"no object named 'nothing'"):
        scene.remove("nothing")
    with pytest.raises(ValueError, match=r"object name 'RARM_TCP' is a robot link"):
        scene.add_box("RARM_TCP", [0, 0, 0], [0.1, 0.1, 0.1])
    with pytest.raises(ValueError, match=r"cables: expected shape \(2, K, 3\)"):
        scene.check_path(np.stack([qr, qr]), np.stack([ql, ql]), cables=np.zeros((3, 2, 3)))


def test_joints_by_arm_name_and_in_arm_order_agree(nextage, scene):
    rng = np.random.default_rng(5)
    lo_r, hi_r = nextage.limits("right")
    lo_l, hi_l = nextage.limits("left")
    qr = lo_r + (hi_r - lo_r) * rng.random((40, 6))
    ql = lo_l + (hi_l - lo_l) * rng.random((40, 6))
    ok, pairs = scene.check_path(qr, ql)
    ok_named, pairs_named = scene.check_states({"left": ql, "right": qr})
    np.testing.assert_array_equal(ok, ok_named)
    assert pairs == pairs_named
    assert 0 < ok.sum() < len(ok)          # the sample has both verdicts
    for i in range(len(ok)):
        assert scene.state_valid({"left": ql[i], "right": qr[i]}) == scene.is_valid(qr[i], ql[i]) == ok[i]
        assert set(scene.state_collisions({"right": qr[i], "left": ql[i]})) == set(pairs[i])
    with pytest.raises(ValueError, match=r"q: expected joints for the arms \['right', 'left'\], got \['right'\]"):
        scene.state_valid({"right": qr[0]})
    with pytest.raises(ValueError, match=r"q_left: expected shape \(6,\)"):
        scene.state_valid({"right": qr[0], "left": ql[0][:4]})
    with pytest.raises(ValueError, match=r"every arm needs the same number of states"):
        scene.check_states({"right": qr, "left": ql[:5]})


def test_threads_do_not_change_the_answer(nextage, scene):
    """A long check_states is split over threads; any count gives the
    serial answer, and a bad count is refused by name."""
    scene.add_box("box", [0.4, -0.2, 1.05], [0.1, 0.16, 0.3])
    qs = {arm: random_configurations(nextage, arm, 600, seed=4 + k) for k, arm in enumerate(nextage.arms)}
    answers = []
    for threads in (1, 2, 5):
        scene.threads = threads
        assert scene.threads == threads
        valid, pairs = scene.check_states(qs)
        answers.append((np.asarray(valid).tolist(), pairs))
    assert 30 < answers[0][0].count(False) < 570
    assert answers[1] == answers[0] and answers[2] == answers[0]
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="threads"):
            scene.threads = bad


def test_the_threads_environment_variable_is_read_and_checked(nextage, monkeypatch):
    monkeypatch.setenv("TETHERPLAN_THREADS", "3")
    assert tp.Scene(nextage).threads == 3
    monkeypatch.setenv("TETHERPLAN_THREADS", "many")
    with pytest.raises(ValueError, match="TETHERPLAN_THREADS.*'many'"):
        tp.Scene(nextage)


@pytest.mark.parametrize("robot_name", ["nextage", "dual_panda"])
def test_steps_proved_free_are_free(robot_name):
    """The core's free_steps_moving against the full check, on link meshes
    (the dual Panda's hulls) as well as primitives: around valid states a
    little short of contact with the table, a box or the robot itself,
    every configuration within the proved steps of the right arm passes."""
    robot = tp.Robot.load(robot_name)
    scene = tp.Scene(robot)
    scene.add_box("box", [0.45, -0.25, 1.05], [0.1, 0.16, 0.3])
    lo, hi = robot.limits("right")
    dof = len(lo)
    rng = np.random.default_rng(3)
    left = robot.home("left")
    proved = proved_near = 0
    for trial in range(500):
        start = np.clip(robot.home("right") + rng.uniform(-0.8, 0.8, dof), lo, hi)
        if not scene.is_valid(start, left):
            assert scene.core.free_steps_moving(np.concatenate([start, left]), "right", np.full(dof, 0.01), 8) == -1
            continue
        direction = rng.uniform(-1, 1, dof)
        line = start + np.linspace(0, 1.5, 151)[:, None] * direction
        valid, _ = scene.check_path(line, np.repeat(left[None], len(line), axis=0))
        near = not valid.all()
        back = max(0.0, 0.01 * np.argmin(valid) - rng.uniform(0.01, 0.15)) if near else 0.0
        q = start + back * direction
        if not scene.is_valid(q, left):
            continue
        largest = rng.uniform(0.001, 0.01)
        step = rng.uniform(0, largest, dof)
        step[trial % dof] = largest
        free = scene.core.free_steps_moving(np.concatenate([q, left]), "right", step, 8)
        assert 0 <= free <= 8
        if free == 0:
            continue
        proved += 1
        proved_near += near
        probes = q + free * step * np.vstack([rng.choice([-1.0, 1.0], (16, dof)), rng.uniform(-1, 1, (8, dof))])
        valid, _ = scene.check_path(probes, np.repeat(left[None], len(probes), axis=0))
        assert valid.all(), f"trial {trial}: {free} steps proved free, probes {np.flatnonzero(~valid)} collide"
    assert proved > 30 and proved_near > 15, (proved, proved_near)
