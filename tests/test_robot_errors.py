"""Bad input names the problem: argument, file, key."""

import copy
import shutil

import numpy as np
import pytest
import yaml

import tetherplan as tp


def test_unknown_arm(nextage):
    with pytest.raises(ValueError, match=r"arm: unknown arm 'middle'.*'right', 'left'"):
        nextage.fk("middle", np.zeros(6))


@pytest.mark.parametrize(
    "q, message",
    [
        (np.zeros(5), r"q: expected shape \(6,\), got \(5,\)"),
        (np.zeros((2, 6)), r"q: expected shape \(6,\)"),
        ([0, 0, np.nan, 0, 0, 0], r"q: contains NaN or inf"),
        ([0, 0, np.inf, 0, 0, 0], r"q: contains NaN or inf"),
        ("high", r"q: expected 6 numbers, got 'high'"),
    ],
)
def test_bad_joint_vectors(nextage, q, message):
    with pytest.raises(ValueError, match=message):
        nextage.fk("right", q)


def test_bad_joint_matrix(nextage):
    with pytest.raises(ValueError, match=r"qs: row 1 contains NaN"):
        nextage.fk_batch("right", [[0] * 6, [0, 0, 0, np.nan, 0, 0]])


def _pose():
    return np.eye(4)


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda m: m[:3], r"pose: expected shape \(4, 4\), got \(3, 4\)"),
        (lambda m: m.__setitem__((0, 3), np.nan) or m, r"pose: not a rigid transform: contains NaN"),
        (lambda m: m.__setitem__((0, 0), 2.0) or m, r"pose: not a rigid transform: rotation part is not orthonormal"),
        (lambda m: m.__setitem__((2, 2), -1.0) or m, r"pose: not a rigid transform: rotation part has determinant -1"),
        (lambda m: m.__setitem__((3, 0), 0.5) or m, r"pose: not a rigid transform: bottom row"),
    ],
)
def test_bad_poses(nextage, mutate, message):
    with pytest.raises(ValueError, match=message):
        nextage.ik("right", mutate(_pose()))


def test_bad_pose_in_batch_names_its_index(nextage):
    poses = np.stack([_pose()] * 3)
    poses[2, 0, 0] = 3.0
    with pytest.raises(ValueError, match=r"poses\[2\]: not a rigid transform"):
        nextage.ik_batch("right", poses)
    with pytest.raises(ValueError, match=r"poses: expected shape \(N, 4, 4\)"):
        nextage.ik_batch("right", np.eye(4))


def test_bad_seed_and_options(nextage):
    with pytest.raises(ValueError, match=r"seed: contains NaN"):
        nextage.ik("right", _pose(), seed=[np.nan] * 6)
    with pytest.raises(ValueError, match=r"seeds: expected 2 rows"):
        nextage.ik_batch("right", np.stack([_pose()] * 2), seeds=np.zeros((3, 6)))
    with pytest.raises(ValueError, match=r"unknown IK option\(s\) \['attempts'\]"):
        nextage.ik("right", _pose(), attempts=3)
    with pytest.raises(ValueError, match=r"rng_seed: expected an integer in \[0, 2\*\*64\)"):
        nextage.ik("right", _pose(), rng_seed=-1)


def test_unknown_robot_name():
    with pytest.raises(tp.TaskError, match=r"unknown robot 'r2d2'.*nextage"):
        tp.Robot.load("r2d2")


def test_missing_description_file(tmp_path):
    with pytest.raises(tp.TaskError, match=r"robot description file not found"):
        tp.Robot.load(tmp_path / "none.yaml")


@pytest.fixture
def description_copy(tmp_path, nextage):
    """A writable copy of the NEXTAGE description and URDF."""
    shutil.copy(nextage.urdf_path, tmp_path / "nextage.urdf")
    doc = yaml.safe_load(open(nextage.description.path))

    def write(mutate=None, urdf_text=None):
        d = copy.deepcopy(doc)
        if mutate:
            mutate(d)
        if urdf_text is not None:
            (tmp_path / "nextage.urdf").write_text(urdf_text)
        path = tmp_path / "robot.yaml"
        path.write_text(yaml.safe_dump(d, sort_keys=False))
        return path

    return write


def test_copied_description_loads(description_copy):
    robot = tp.Robot.load(description_copy())
    assert robot.arms == ("right", "left")


def test_description_names_missing_link(description_copy):
    path = description_copy(lambda d: d["arms"]["right"].__setitem__("tcp_link", "RARM_NOWHERE"))
    with pytest.raises(tp.TaskError, match=r"robot.yaml: arms.right.tcp_link: link 'RARM_NOWHERE' is not in the URDF"):
        tp.Robot.load(path)


def test_description_names_missing_finger_link(description_copy):
    path = description_copy(lambda d: d["gripper"]["left"].__setitem__("finger_links", ["NOPE"]))
    with pytest.raises(tp.TaskError, match=r"gripper.left.finger_links: link 'NOPE'"):
        tp.Robot.load(path)


def test_description_joint_list_must_match_chain(description_copy):
    path = description_copy(lambda d: d["arms"]["left"]["joints"].reverse())
    with pytest.raises(tp.TaskError, match=r"arms.left.joints: the chain .* has joints"):
        tp.Robot.load(path)


def test_description_wrong_types(description_copy):
    path = description_copy(lambda d: d["home"].__setitem__("right", [0, 0, "bent", 0, 0, 0]))
    with pytest.raises(tp.TaskError, match=r"home.right\[2\]: expected a finite number, got 'bent'"):
        tp.Robot.load(path)
    path = description_copy(lambda d: d.pop("arms"))
    with pytest.raises(tp.TaskError, match=r"robot.yaml: arms: missing required key"):
        tp.Robot.load(path)


def test_description_home_outside_limits(description_copy):
    path = description_copy(lambda d: d["home"]["right"].__setitem__(2, 0.0))
    with pytest.raises(tp.TaskError, match=r"home.right\[2\]: 0.0 is outside the planning limits"):
        tp.Robot.load(path)


def test_description_unknown_fixed_joint(description_copy):
    path = description_copy(lambda d: d["fixed_joints"].__setitem__("NECK", 0.0))
    with pytest.raises(tp.TaskError, match=r"fixed_joints.NECK: no movable joint"):
        tp.Robot.load(path)


def test_malformed_urdf(description_copy):
    path = description_copy(urdf_text="<robot name='x'><link name='a'></robot")
    with pytest.raises(tp.TaskError, match=r"nextage.urdf: not a valid URDF"):
        tp.Robot.load(path)


def test_urdf_with_dangling_joint(description_copy):
    text = ("<robot name='x'><link name='a'/><joint name='j' type='fixed'>"
            "<parent link='a'/><child link='ghost'/></joint></robot>")
    path = description_copy(urdf_text=text)
    with pytest.raises(tp.TaskError, match=r"nextage.urdf: not a valid URDF"):
        tp.Robot.load(path)


def test_missing_urdf(description_copy):
    path = description_copy(lambda d: d.__setitem__("urdf", "gone.urdf"))
    with pytest.raises(tp.TaskError, match=r"robot.yaml: urdf: URDF file .*gone.urdf does not exist"):
        tp.Robot.load(path)


def test_invalid_yaml(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("arms: [unclosed\n")
    with pytest.raises(tp.TaskError, match=r"bad.yaml: not valid YAML"):
        tp.Robot.load(path)


def test_complex_and_none_entries_are_refused(nextage):
    with pytest.raises(ValueError, match=r"q: expected 6 numbers"):
        nextage.fk("right", np.zeros(6) + 1j)
    with pytest.raises(ValueError, match=r"q: expected 6 numbers"):
        nextage.fk("right", [None] * 6)


def test_bad_ik_option_types(nextage):
    for options, message in [({"max_attempts": 1.5}, "max_attempts: expected an integer"),
                             ({"max_iterations": True}, "max_iterations: expected an integer"),
                             ({"time_limit": None}, "time_limit: expected a non-negative number"),
                             ({"position_tolerance": 0}, "position_tolerance: expected a positive number")]:
        with pytest.raises(ValueError, match=message):
            nextage.ik("right", _pose(), **options)
    with pytest.raises(ValueError, match=r"rng_seed: expected an integer in"):
        nextage.ik("right", _pose(), rng_seed=2**64)
    with pytest.raises(ValueError, match=r"'seeds'"):
        nextage.ik_batch("right", _pose()[None], seed=np.zeros(6))
    with pytest.raises(ValueError, match=r"seeds: expected 6 numbers"):
        nextage.ik_batch("right", _pose()[None], seeds=["a"] * 6)


def test_load_with_a_non_path(tmp_path):
    with pytest.raises(tp.TaskError, match=r"robot: expected a built-in robot name"):
        tp.Robot.load(None)


def test_fixed_joint_on_an_arm_chain(description_copy):
    path = description_copy(lambda d: d["fixed_joints"].__setitem__("RARM_JOINT0", 0.5))
    with pytest.raises(tp.TaskError, match=r"arms.right: joint RARM_JOINT0 is also in fixed_joints"):
        tp.Robot.load(path)


def test_joint_shared_by_two_arms(description_copy):
    def share(d):
        d["arms"]["right"]["base_link"] = "WAIST"
        d["arms"]["left"]["base_link"] = "WAIST"
        d["arms"]["right"]["joints"].insert(0, "CHEST_JOINT0")
        d["arms"]["left"]["joints"].insert(0, "CHEST_JOINT0")
        d["home"]["right"].insert(0, 0.0)
        d["home"]["left"].insert(0, 0.0)
        d["fixed_joints"].pop("CHEST_JOINT0")
    with pytest.raises(tp.TaskError, match=r"arms.left: joint CHEST_JOINT0 is also in arms.right"):
        tp.Robot.load(description_copy(share))


def test_description_odd_yaml_values(description_copy, tmp_path):
    path = description_copy(lambda d: d["arms"].__setitem__(1, d["arms"].pop("left")))
    with pytest.raises(tp.TaskError, match=r"arms.1: arm names must be strings"):
        tp.Robot.load(path)
    path = description_copy(lambda d: d.__setitem__("planning_limit_margin", 10**400))
    with pytest.raises(tp.TaskError, match=r"planning_limit_margin: expected a finite number"):
        tp.Robot.load(path)
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"name: \xff\xfe\n")
    with pytest.raises(tp.TaskError, match=r"binary.yaml: not a text \(UTF-8\) file"):
        tp.Robot.load(binary)


def test_zero_joint_axis_names_the_file(description_copy, nextage):
    text = open(nextage.urdf_path).read().replace('<axis xyz="1 0 0"/>', '<axis xyz="0 0 0"/>', 1)
    with pytest.raises(tp.TaskError, match=r"nextage.urdf: joint '.*' has a zero-length axis"):
        tp.Robot.load(description_copy(urdf_text=text))


def test_demo_output_path_is_a_file(tmp_path, capsys):
    from tetherplan.cli.main import main

    blocker = tmp_path / "taken"
    blocker.write_text("")
    assert main(["demo", "--out", str(blocker)]) == 1
    assert "Traceback" not in capsys.readouterr().err
