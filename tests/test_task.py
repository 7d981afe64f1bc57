"""Task files: the benchmark tasks, defaults, the to_dict round trip and the
error messages (file, line, key path, what was expected)."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

import tetherplan as tp
import tetherplan.paper
from tetherplan.io.task import BALANCER_ANCHOR, FIXED_ANCHOR, FIXED_LENGTH, PLANNER_DEFAULTS, REST_HEIGHT, load_goal_catalogue, load_task, task_from_dict

PAPER = Path(tetherplan.paper.__file__).resolve().parent
TABLE_I = {"bench1": [1, 6, 3], "bench2": [2, 1, 3], "bench3": [3, 4, 5], "bench4": [4, 1, 5],
           "bench5": [7, 6, 2], "bench6": [5, 4, 1]}

MINIMAL = """\
format: tetherplan.task/1
goals:
  - position: [0.40, -0.10, 1.20]
    quaternion: [0, 0.7071068, 0, 0.7071068]
"""


def write(tmp_path, text, name="t.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def error_of(tmp_path, text, name="t.yaml"):
    with pytest.raises(tp.TaskError) as info:
        load_task(write(tmp_path, text, name))
    return str(info.value)


# -- the benchmark tasks -----------------------------------------------------

@pytest.mark.parametrize("name", sorted(TABLE_I))
def test_benchmark_tasks_load_with_defaults(name):
    task = load_task(PAPER / "tasks" / f"{name}.yaml")
    assert task.name == name
    assert task.robot == "nextage" and task.tool == "screwdriver" and task.slider == "slider"
    assert task.cable.mode == "balancer"
    assert task.cable.anchor.tolist() == list(BALANCER_ANCHOR)
    assert task.cable.length == 1.5 and task.cable.radius == 0.004
    assert task.slider_rest == 0.15
    assert task.planner == {**PLANNER_DEFAULTS, **task.planner} and set(task.planner) == set(PLANNER_DEFAULTS)
    assert task.seed == 0 and task.obstacles == []
    # Goals by reference into the one catalogue, in Table I order.
    assert task.goal_refs == TABLE_I[name]
    assert task.goal_names == [f"g{i}" for i in TABLE_I[name]]
    catalogue = load_goal_catalogue(PAPER / "goals.yaml")
    for (_, pose), ref in zip(task.goals, TABLE_I[name]):
        np.testing.assert_array_equal(pose, catalogue[ref - 1][1])
    # Default start: hanging at rest, tail up, T under the balancer.
    x = task.initial_tool_pose
    np.testing.assert_allclose(x[:3, 0], [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(x[:3, 1], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(task.tail_point(x), [0.45, 0.0, REST_HEIGHT], atol=1e-12)
    np.testing.assert_allclose(task.slider_rest_position(), [0.45, 0.0, REST_HEIGHT + 0.15], atol=1e-12)


def test_goal_catalogue_rules():
    goals = load_goal_catalogue(PAPER / "goals.yaml")
    assert len(goals) == 7
    positions = np.array([p[:3, 3] for _, p in goals])
    d = np.linalg.norm(positions[:, None] - positions[None], axis=2) + np.eye(7)
    assert d.min() >= 0.08
    assert np.all((positions[:, 0] >= 0.30) & (positions[:, 0] <= 0.55))
    assert np.all((positions[:, 1] >= -0.20) & (positions[:, 1] <= 0.15))
    assert np.all((positions[:, 2] >= 1.0) & (positions[:, 2] <= 1.45))
    tips = np.array([p[:3, 0] for _, p in goals])
    for direction in ([0, 0, -1], [1, 0, 0], [0, 1, 0], [0, -1, 0]):  # down, forward, left, right
        assert np.max(tips @ direction) > 0.99
    for _, p in goals:
        tail = p[:3, :3] @ [-0.11, 0, 0] + p[:3, 3]
        assert tail[2] < BALANCER_ANCHOR[2]


@pytest.mark.parametrize("name", sorted(TABLE_I))
def test_to_dict_round_trip(tmp_path, name):
    task = load_task(PAPER / "tasks" / f"{name}.yaml")
    d = task.to_dict()
    json.dumps(d)  # JSON-serialisable as is
    assert d["format"] == "tetherplan.task/1"
    assert d["initial_tool_pose"].keys() == {"position", "quaternion"}
    assert d["planner"] == task.planner and d["cable"]["anchor"] == list(BALANCER_ANCHOR)
    again = load_task(write(tmp_path, yaml.safe_dump(d, sort_keys=False), f"{name}.yaml"))
    assert again == task
    for (n1, p1), (n2, p2) in zip(task.goals, again.goals):
        assert n1 == n2
        np.testing.assert_allclose(p1, p2, atol=1e-12)
    np.testing.assert_allclose(again.initial_tool_pose, task.initial_tool_pose, atol=1e-12)
    # And through JSON, as a result file embeds it.
    assert task_from_dict(json.loads(json.dumps(d)), name=name) == task


def test_minimal_task_defaults(tmp_path):
    task = load_task(write(tmp_path, MINIMAL, "bench9.yaml"))
    assert task.name == "bench9"
    assert task.goal_names == ["g1"]
    np.testing.assert_allclose(task.goals[0][1][:3, 0], [0, 0, -1], atol=1e-6)  # quaternion normalised
    assert np.allclose(np.linalg.det(task.goals[0][1][:3, :3]), 1.0)
    d = task.to_dict()
    assert d["seed"] == 0 and d["obstacles"] == [] and d["cable"]["mode"] == "balancer"


def test_fixed_mode_rotation_obstacles_and_floats(tmp_path):
    text = """\
format: tetherplan.task/1
name: fixed1
cable: {mode: fixed}
initial_tool_pose:
  position: [0.45, 0.0, 1.19]
  rotation: [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]
goals:
  - {name: a, position: [0.40, -0.1, 1.1], rotation: [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]}
obstacles:
  - {center: [0.5, 0.2, 1.0], size: [0.1, 0.1, 0.2], yaw: 0.3}
  - {name: post, type: cylinder, center: [0.6, -0.2, 1.0], radius: 0.03, length: 0.2}
planner: {resolution: 1e-2, holding_arm: right}
seed: 7
"""
    task = load_task(write(tmp_path, text))
    assert task.cable.anchor.tolist() == list(FIXED_ANCHOR) and task.cable.length == FIXED_LENGTH
    assert task.planner["resolution"] == 0.01  # 1e-2 is a number, not the string '1e-2'
    assert task.obstacles[0] == {"name": "obstacle1", "type": "box", "center": [0.5, 0.2, 1.0],
                                 "size": [0.1, 0.1, 0.2], "yaw": 0.3}
    assert task.obstacles[1]["type"] == "cylinder" and task.seed == 7
    assert task.goal_names == ["a"]
    scene = tp.Scene(tp.Robot.load("nextage"))
    task.add_obstacles(scene)
    assert {"obstacle1", "post"} <= set(scene.objects)
    assert load_task(write(tmp_path, yaml.safe_dump(task.to_dict()), "again.yaml")) == task


def test_goal_refs_by_number_name_and_mapping(tmp_path):
    goals = (PAPER / "goals.yaml").as_posix()
    text = f"format: tetherplan.task/1\ngoal_set: {goals}\ngoals: [2, g5, {{ref: 1, name: home_goal}}]\n"
    task = load_task(write(tmp_path, text))
    assert task.goal_names == ["g2", "g5", "home_goal"] and task.goal_refs == [2, 5, 1]


# -- errors --------------------------------------------------------------------

def test_malformed_yaml(tmp_path):
    msg = error_of(tmp_path, "format: tetherplan.task/1\ngoals: [1, 2\nseed: 0\n")
    assert re.match(r".*t\.yaml:3: not valid YAML: .*", msg), msg


def test_missing_goals(tmp_path):
    msg = error_of(tmp_path, "format: tetherplan.task/1\nname: x\n")
    assert msg.endswith("t.yaml: goals: missing required key"), msg


def test_position_not_numbers_has_line(tmp_path):
    text = MINIMAL + "  - position: high\n    quaternion: [0, 0, 0, 1]\n"
    msg = error_of(tmp_path, text, "bench1.yaml")
    assert msg.endswith("bench1.yaml:5: goals[1].position: expected 3 numbers, got 'high'"), msg


def test_non_orthonormal_rotation(tmp_path):
    text = "format: tetherplan.task/1\ngoals:\n  - position: [0.4, 0, 1.2]\n    rotation: [[1, 0, 0], [0, 1, 0], [0, 0.1, 1]]\n"
    msg = error_of(tmp_path, text)
    assert "t.yaml:4: goals[0].rotation: expected an orthonormal 3x3 matrix" in msg, msg


def test_reflection_rotation(tmp_path):
    text = "format: tetherplan.task/1\ngoals:\n  - position: [0.4, 0, 1.2]\n    rotation: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]\n"
    assert "goals[0].rotation: expected a rotation, got a reflection" in error_of(tmp_path, text)


def test_zero_quaternion(tmp_path):
    text = "format: tetherplan.task/1\ngoals:\n  - position: [0.4, 0, 1.2]\n    quaternion: [0, 0, 0, 0]\n"
    msg = error_of(tmp_path, text)
    assert "t.yaml:4: goals[0].quaternion: expected a non-zero quaternion [x, y, z, w], got [0, 0, 0, 0]" in msg


def test_unknown_planner_key(tmp_path):
    msg = error_of(tmp_path, MINIMAL + "planner:\n  alpha: 0.1\n")
    assert "t.yaml:6: planner.alpha: unknown key (did you mean 'alpha_s'?); known keys: alpha_s," in msg, msg


def test_wrong_format(tmp_path):
    msg = error_of(tmp_path, MINIMAL.replace("task/1", "task/2"))
    assert "t.yaml:1: format: expected 'tetherplan.task/1', got 'tetherplan.task/2'" in msg, msg
    assert "format: missing required key" in error_of(tmp_path, "goals: [1]\n")


def test_unknown_cable_mode(tmp_path):
    msg = error_of(tmp_path, MINIMAL + "cable:\n  mode: slack\n")
    assert "t.yaml:6: cable.mode: expected balancer or fixed, got 'slack'" in msg, msg


def test_negative_box_size(tmp_path):
    msg = error_of(tmp_path, MINIMAL + "obstacles:\n  - {name: b, type: box, center: [0.5, 0, 1], size: [0.1, -0.1, 0.2]}\n")
    assert "t.yaml:6: obstacles[0].size[1]: expected a positive number, got -0.1" in msg, msg


def test_goal_ref_out_of_range(tmp_path):
    text = f"format: tetherplan.task/1\ngoal_set: {(PAPER / 'goals.yaml').as_posix()}\ngoals: [1, 9]\n"
    msg = error_of(tmp_path, text)
    assert re.search(r"t\.yaml:3: goals\[1\]: goal 9 is not in .*goals\.yaml \(it has goals 1 to 7\)", msg), msg
    assert "no goal named 'g77'" in error_of(tmp_path, text.replace("[1, 9]", "[g77]"))
    assert "needs a goal catalogue" in error_of(tmp_path, "format: tetherplan.task/1\ngoals: [1]\n")


def test_relative_robot_path_missing(tmp_path):
    msg = error_of(tmp_path, MINIMAL + "robot: robots/mine.yaml\n")
    expected = f"t.yaml:5: robot: robot description file not found: {tmp_path / 'robots' / 'mine.yaml'}"
    assert expected in msg, msg
    assert "unknown robot 'robbie'" in error_of(tmp_path, MINIMAL + "robot: robbie\n")
    assert "unknown tool 'hammer'" in error_of(tmp_path, MINIMAL + "tool: hammer\n")


def test_other_semantic_errors(tmp_path):
    # duplicate key, ref and pose together, missing orientation, NaN, T above the balancer
    assert "t.yaml:3: seed: duplicate key (first given on line 2)" in error_of(
        tmp_path, "format: tetherplan.task/1\nseed: 1\nseed: 2\ngoals: [1]\n")
    assert "not both" in error_of(
        tmp_path, "format: tetherplan.task/1\ngoals:\n  - {ref: 1, position: [0, 0, 1], quaternion: [0, 0, 0, 1]}\n")
    assert "goals[0]: missing orientation" in error_of(
        tmp_path, "format: tetherplan.task/1\ngoals:\n  - {position: [0.4, 0, 1.2]}\n")
    assert "goals[0].position: expected finite numbers" in error_of(
        tmp_path, "format: tetherplan.task/1\ngoals:\n  - {position: [.nan, 0, 1.2], quaternion: [0, 0, 0, 1]}\n")
    assert "not below the balancer anchor" in error_of(
        tmp_path, "format: tetherplan.task/1\ngoals:\n  - {position: [0.4, 0, 1.9], quaternion: [0, 0, 0, 1]}\n")
    assert "more than the cable length" in error_of(tmp_path, MINIMAL + "cable: {mode: fixed, length: 0.3}\n")
    assert "'table' is reserved" in error_of(
        tmp_path, MINIMAL + "obstacles:\n  - {name: table, center: [0.5, 0, 1], size: [0.1, 0.1, 0.1]}\n")
    assert "obstacles[0].radius: does not apply to a box obstacle" in error_of(
        tmp_path, MINIMAL + "obstacles:\n  - {center: [0.5, 0, 1], size: [0.1, 0.1, 0.1], radius: 1}\n")
    assert "absent.yaml: file not found" in error_of_missing(tmp_path)


def error_of_missing(tmp_path):
    with pytest.raises(tp.TaskError) as info:
        load_task(tmp_path / "absent.yaml")
    return str(info.value)


def test_schema_is_valid_json_schema():
    import jsonschema

    from tetherplan.io.task import schema

    jsonschema.Draft202012Validator.check_schema(schema())
