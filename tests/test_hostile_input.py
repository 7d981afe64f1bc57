"""Hostile but fair input: numbers out of a work cell's scale, broken
meshes, broken result files, bad output paths, huge task files and
interrupts all end with a clear message and exit status 1 (or 130 / 143 for
signals), never a traceback or a result the checker rejects."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

import tetherplan as tp
from tetherplan.cli.main import main
from tetherplan.cli.outputs import MANIFEST, Outputs, clear_previous, write_manifest
from tetherplan.geometry.bounds import MAX_COORDINATE, MAX_OBSTACLES, MAX_TASK_BYTES
from tetherplan.io.result import validate_result
from tetherplan.paper import GOALS, task_path

GOALS = str(task_path(4).parent.parent / "goals.yaml")


def _task(tmp_path, text, name="t.yaml"):
    path = tmp_path / name
    path.write_text(f"format: tetherplan.task/1\ngoal_set: {GOALS}\ngoals: [4, 1]\n" + text)
    return path


@pytest.mark.parametrize("text, key", [
    ("obstacles:\n  - {type: box, center: [3, 0, 1], size: [1e308, 0.1, 0.1]}\n", "obstacles[0].size"),
    ("obstacles:\n  - {type: box, center: [3, 0, 1], size: [1e20, 0.1, 0.1]}\n", "obstacles[0].size"),
    ("obstacles:\n  - {type: sphere, center: [1e9, 0, 1], radius: 0.1}\n", "obstacles[0].center"),
    ("obstacles:\n  - {type: cylinder, center: [1, 0, 1], radius: 0.1, length: 1e300}\n", "obstacles[0].length"),
    ("cable: {anchor: [0.45, 0, 1e308]}\n", "cable.anchor"),
    ("cable: {radius: 1e-9}\n", "cable.radius"),
    ("initial_tool_pose: {position: [0, 0, 1e200], quaternion: [0, 0, 0, 1]}\n", "initial_tool_pose.position"),
    ("planner: {resolution: 1e-12}\n", "planner.resolution"),
])
def test_numbers_beyond_a_work_cell_are_refused_by_key(tmp_path, text, key):
    path = _task(tmp_path, text)
    with pytest.raises(tp.TaskError) as info:
        tp.load_task(path)
    message = str(info.value)
    assert message.startswith(f"{path}:") and f": {key}: expected" in message, message


def test_seed_limit_is_stated(tmp_path):
    with pytest.raises(tp.TaskError, match=r"seed: .*2\*\*63 - 1"):
        tp.load_task(_task(tmp_path, f"seed: {2**70}\n"))


def test_obstacle_count_and_file_size_limits(tmp_path):
    boxes = "".join(f"  - {{center: [5, {i * 0.001:.3f}, 1], size: [0.01, 0.01, 0.01]}}\n"
                    for i in range(MAX_OBSTACLES + 1))
    path = _task(tmp_path, "obstacles:\n" + boxes)
    with pytest.raises(tp.TaskError, match=f"obstacles: {MAX_OBSTACLES + 1:,} obstacles, over the limit of "
                                           f"{MAX_OBSTACLES:,}.*--allow-large"):
        tp.load_task(path)
    assert len(tp.load_task(path, allow_large=True).obstacles) == MAX_OBSTACLES + 1
    big = _task(tmp_path, "description: '" + "x" * MAX_TASK_BYTES + "'\n", "big.yaml")
    with pytest.raises(tp.TaskError, match=f"over the limit of {MAX_TASK_BYTES:,} bytes"):
        tp.load_task(big)


MESHES = {
    "empty.stl": (b"", "the mesh file is empty"),
    "three.obj": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "degenerate: 3 distinct vertices"),
    "nan.obj": (b"v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv nan 0 0.1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n", "not finite"),
    "flat.obj": (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n", "in one plane"),
    "garbage.stl": (bytes(range(256)) * 7, "mesh"),
    "huge.obj": (b"v 0 0 0\nv 1e6 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n", "within"),
}


@pytest.mark.parametrize("name", sorted(MESHES))
def test_bad_tool_meshes_are_task_errors_naming_file_and_defect(tmp_path, name):
    data, defect = MESHES[name]
    (tmp_path / name).write_bytes(data)
    (tmp_path / "tool.yaml").write_text(f"mesh: {name}\ntail: [0, 0, 0]\ntail_normal: [1, 0, 0]\n")
    with pytest.raises(tp.TaskError) as info:
        tp.load_task(_task(tmp_path, "tool: tool.yaml\n"))
    message = str(info.value)
    assert name in message and defect in message and "charset_normalizer" not in message, message


@pytest.fixture(scope="module")
def result_file(tmp_path_factory, planned):
    result = planned(task_path(4), "omms")
    path = tmp_path_factory.mktemp("result") / "r.json"
    path.write_text(json.dumps(result))
    return result, path


@pytest.mark.parametrize("command", ["check", "sim"])
@pytest.mark.parametrize("urdf", ["missing", "not xml", "not a robot"])
def test_result_with_a_bad_urdf_is_a_clean_error(tmp_path, result_file, capsys, command, urdf):
    result, _ = result_file
    result = json.loads(json.dumps(result))
    bad = tmp_path / "robot.urdf"
    if urdf != "missing":
        bad.write_text("this is { not xml" if urdf == "not xml" else "<html><body/></html>")
    result["robot"]["urdf_path"] = str(bad)
    path = tmp_path / "r.json"
    path.write_text(json.dumps(result))
    assert main([command, str(path)]) == 1
    err = capsys.readouterr().err
    assert "robot.urdf_path" in err and str(bad) in err and "Traceback" not in err, err


@pytest.mark.parametrize("field, value", [
    (("states", 3, "q_right"), [0.0]),
    (("states", 3, "grasp"), 99),
    (("states", 0, "cable"), "none"),
    (("grasps",), None),
    (("robot", "joint_names", "left"), 7),
    (("summary", "success"), "yes"),
])
def test_result_fields_are_validated_before_use(result_file, field, value):
    result, _ = result_file
    result = json.loads(json.dumps(result))
    target = result
    for key in field[:-1]:
        target = target[key]
    target[field[-1]] = value
    with pytest.raises(tp.TaskError, match=".".join(str(k) for k in field if not isinstance(k, int)).split(".")[-1]):
        validate_result(result, "r.json")
    assert not tp.check_result(result).ok


def test_checker_refuses_a_world_beyond_the_bounds(result_file):
    result, _ = result_file
    result = json.loads(json.dumps(result))
    result["task"]["obstacles"] = [{"name": "bar", "type": "box", "center": [3.0, 0.0, 1.0],
                                    "size": [1e308, 0.1, 0.1], "yaw": 0.0}]
    report = tp.check_result(result, collisions=False)
    assert not report.ok and any("task.obstacles[0].size" in p for p in report.problems), report.problems
    result["task"]["obstacles"] = []
    result["cable"]["anchor"] = result["task"]["cable"]["anchor"] = [0.45, 0.0, 2 * MAX_COORDINATE]
    assert not tp.check_result(result, collisions=False).ok


@pytest.mark.parametrize("where", ["folder", "under a file"])
def test_unwritable_output_is_refused_before_planning(tmp_path, capsys, monkeypatch, where):
    import tetherplan.cli.plan as plan_command

    planned = []
    monkeypatch.setattr(plan_command, "plan_task", lambda *a, **k: planned.append(a))
    target = tmp_path if where == "folder" else tmp_path / "file.txt" / "r.json"
    (tmp_path / "file.txt").write_text("x")
    assert main(["plan", str(task_path(1)), "--planner", "omms+cmms", "-o", str(target), "--quiet"]) == 1
    assert planned == []          # refused up front, before any planning
    err = capsys.readouterr().err
    assert f"-o {target}" in err and "Traceback" not in err, err


def test_an_existing_output_file_is_overwritten_not_refused(tmp_path):
    from tetherplan.cli.outputs import check_output_file

    old = tmp_path / "r.json"
    old.write_text("{}")
    assert check_output_file(old, "-o") == old
    assert check_output_file(tmp_path / "new" / "r.json", "-o") == tmp_path / "new" / "r.json"


def test_sim_outputs_are_checked_first(tmp_path, result_file, capsys):
    _, path = result_file
    assert main(["sim", str(path), "--gif", str(tmp_path), "--quiet"]) == 1
    assert "--gif" in capsys.readouterr().err


def test_bench_manifest_lists_this_run_and_clears_the_previous(tmp_path):
    (tmp_path / "keep.txt").write_text("not ours")
    outputs = Outputs([tmp_path])
    (tmp_path / "table1.json").write_text("{}")
    (tmp_path / "table2").mkdir()
    (tmp_path / "table2" / "trial1.json").write_text("{}")
    write_manifest(tmp_path, outputs, "bench paper")
    listed = json.loads((tmp_path / MANIFEST).read_text())["files"]
    assert sorted(listed) == ["table1.json", "table2/trial1.json"]
    clear_previous(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]


# The command as a user at a terminal starts it: a test run started in the
# background (`make test &`) hands its children SIGINT ignored, which Python
# then keeps ignoring, as it should for a background job.
_AT_A_TERMINAL = ("import runpy, signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
                  "sys.argv[0] = 'tetherplan'; runpy.run_module('tetherplan.cli', run_name='__main__')")


def _start(args, tmp_path):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-c", _AT_A_TERMINAL, *args], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("sig, status, word, after", [(signal.SIGINT, 130, "interrupted", 4.0),
                                                      (signal.SIGTERM, 143, "terminated", 4.0),
                                                      (signal.SIGINT, 130, "interrupted", 0.6)])
def test_a_signal_ends_a_running_plan_cleanly(tmp_path, sig, status, word, after):
    """Once it plans (4 s in), and while it still imports (0.6 s in: a Ctrl-C
    there used to be lost in trimesh's optional imports, or end the command
    on a traceback)."""
    out = tmp_path / "r.json"
    # Twenty-one goals keep O+C planning for 20 s or more, well past the 4 s the
    # process needs to import and start; benchmark 1 alone can end within 4 s.
    task = tmp_path / "long.yaml"
    task.write_text(f"format: tetherplan.task/1\ngoal_set: {GOALS}\ngoals: {[1, 6, 3, 5, 4, 2, 7] * 3}\n")
    proc = _start(["plan", str(task), "--planner", "omms+cmms", "-o", str(out), "--quiet"], tmp_path)
    time.sleep(after)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == status, (stdout, stderr)
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert lines == [f"tetherplan: {word}"], stderr
    assert "Traceback" not in stderr and not out.exists()
