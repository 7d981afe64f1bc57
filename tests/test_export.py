"""`tetherplan export`: the timed trajectory of benchmark 4's plans checked
independently of the exporter: the limits read from the URDF and the
description files themselves, velocities and accelerations by finite
differences of the positions, the distance from the planned polyline and
the order along it by brute force, rest at both ends; the file formats;
clear errors for bad input; the replay on the trajectory's clock."""

import csv
import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

from tetherplan.cli.main import main
from tetherplan.paper import task_path

pytest.importorskip("toppra")

from tetherplan.timing.parameterise import time_parameterise  # noqa: E402

TOLERANCE = 2e-3     # rad off the planned path


def limits_from_files(result):
    root = ET.parse(result["robot"]["urdf_path"]).getroot()
    velocity = {j.get("name"): float(j.find("limit").get("velocity")) for j in root.iter("joint")
                if j.find("limit") is not None and j.find("limit").get("velocity")}
    doc = yaml.safe_load(Path(result["robot"]["description"]).read_text())
    names, acc = [], []
    for arm, joints in result["robot"]["joint_names"].items():
        a = doc["acceleration_limits"][arm]
        names += joints
        acc += [a] * len(joints) if isinstance(a, (int, float)) else a
    return names, np.array([velocity[n] for n in names]), np.array(acc, float)


def planned_path(result):
    return np.array([s["q_right"] + s["q_left"] for s in result["states"]], float)


def nearest_on_polyline(points, q):
    """(distance, arc-length position) of each point's nearest polyline point."""
    a, ab = q[:-1], np.diff(q, axis=0)
    seg = np.linalg.norm(ab, axis=1)
    start = np.r_[0.0, np.cumsum(seg)][:-1]
    out_d, out_s = [], []
    for p in points:
        t = np.clip(((p - a) * ab).sum(1) / np.maximum(seg ** 2, 1e-18), 0, 1)
        d = np.linalg.norm(a + t[:, None] * ab - p, axis=1)
        k = int(np.argmin(d))
        out_d.append(d[k])
        out_s.append(start[k] + t[k] * seg[k])
    return np.array(out_d), np.array(out_s)


@pytest.fixture(scope="module")
def exported(planned):
    out = {}
    for planner in ("omms+cmms", "omms"):
        result = planned(task_path(4), planner)
        out[planner] = (result, time_parameterise(result))
    return out


@pytest.mark.parametrize("planner", ["omms+cmms", "omms"])
def test_within_the_limits_by_finite_differences(exported, planner):
    result, traj = exported[planner]
    names, vmax, amax = limits_from_files(result)
    assert traj["joint_names"] == names
    t, p = np.asarray(traj["times"]), np.asarray(traj["positions"])
    v, a = np.asarray(traj["velocities"]), np.asarray(traj["accelerations"])
    # Mean velocity over each interval: never above the largest instantaneous one.
    fd_v = np.diff(p, axis=0) / np.diff(t)[:, None]
    assert np.max(np.abs(fd_v) / vmax) <= 1.0 + 1e-6
    # Second differences on the uniform samples: a weighted mean of the acceleration.
    dt = t[1] - t[0]
    uniform = np.flatnonzero(np.abs(np.diff(t) - dt) < 1e-9)
    inner = uniform[(uniform + 2 < len(t)) & np.isin(uniform + 1, uniform)]
    fd_a = (p[inner + 2] - 2 * p[inner + 1] + p[inner]) / dt ** 2
    assert np.max(np.abs(fd_a) / amax) <= 1.0 + 1e-6
    # The samples' own velocities and accelerations.
    assert np.max(np.abs(v) / vmax) <= 1.0 + 1e-9 and np.max(np.abs(a) / amax) <= 1.0 + 1e-9
    # ... and they are the derivatives of the positions: the trapezoid rule on the
    # velocities, off by at most (2 amax) dt^2 / 8 with |acceleration| <= amax.
    trapezoid = np.abs(np.diff(p, axis=0) - 0.5 * (v[1:] + v[:-1]) * np.diff(t)[:, None])
    assert np.all(trapezoid <= amax * np.diff(t)[:, None] ** 2 / 4 + 1e-12)
    assert traj["measured"]["max_velocity_ratio"] <= 1.0 and traj["measured"]["max_acceleration_ratio"] <= 1.0


@pytest.mark.parametrize("planner", ["omms+cmms", "omms"])
def test_on_the_planned_path_in_order_and_at_rest_at_both_ends(exported, planner):
    result, traj = exported[planner]
    q = planned_path(result)
    p, v = np.asarray(traj["positions"]), np.asarray(traj["velocities"])
    np.testing.assert_allclose(p[0], q[0], atol=1e-9)
    np.testing.assert_allclose(p[-1], q[-1], atol=1e-9)
    assert np.abs(v[0]).max() < 1e-9 and np.abs(v[-1]).max() < 1e-9
    distance, along = nearest_on_polyline(p, q)
    assert distance.max() <= TOLERANCE
    # In order: the nearest path position never runs back by more than the tolerance ...
    assert np.min(np.diff(along)) >= -TOLERANCE
    # ... and never skips ahead by more than the joints could move in one sample.
    names, vmax, _ = limits_from_files(result)
    assert np.max(np.diff(along)) <= np.linalg.norm(vmax) * np.max(np.diff(traj["times"])) + TOLERANCE
    # Every planned state is passed: at the time the file gives for it.
    t = np.asarray(traj["times"])
    at_states = np.array([[np.interp(ts, t, p[:, j]) for j in range(p.shape[1])] for ts in traj["state_times"]])
    assert np.max(np.linalg.norm(at_states - q, axis=1)) < 0.02
    assert np.all(np.diff(traj["state_times"]) >= 0)


def test_file_formats_and_summary(exported, tmp_path, planned):
    result, _ = exported["omms"]
    path = tmp_path / "b4.json"
    path.write_text(json.dumps(result))
    assert main(["export", str(path), "--out", str(tmp_path / "t.json")]) == 0
    data = json.loads((tmp_path / "t.json").read_text())
    assert data["format"] == "tetherplan.trajectory/1"
    assert {"joint_names", "times", "positions", "velocities", "accelerations", "summary"} <= set(data)
    assert data["summary"] == result["summary"] and len(data["positions"][0]) == 12
    assert main(["export", str(path), "--out", str(tmp_path / "t.csv")]) == 0
    rows = list(csv.reader((tmp_path / "t.csv").open()))
    assert rows[0][0] == "time" and len(rows[0]) == 1 + 3 * 12 and rows[0][1] == "pos:" + data["joint_names"][0]
    assert len(rows) == 1 + len(data["times"])
    np.testing.assert_allclose(np.array(rows[1:], float)[:, 1:13], data["positions"], atol=1e-6)


def test_bad_input_is_a_clear_error(exported, tmp_path, capsys):
    result, _ = exported["omms"]
    empty = dict(result, states=[])
    (tmp_path / "empty.json").write_text(json.dumps(empty))
    assert main(["export", str(tmp_path / "empty.json"), "--out", str(tmp_path / "x.json")]) == 1
    assert "no states" in capsys.readouterr().err
    failed = dict(result, summary=dict(result["summary"], success=False, failure_reason="no path"))
    (tmp_path / "failed.json").write_text(json.dumps(failed))
    assert main(["export", str(tmp_path / "failed.json"), "--out", str(tmp_path / "x.json")]) == 1
    err = capsys.readouterr().err
    assert "failed plan" in err and "--force" in err
    assert main(["export", str(tmp_path / "failed.json"), "--out", str(tmp_path / "x.json"), "--force"]) == 0
    urdf = Path(result["robot"]["urdf_path"]).read_text()
    stripped = tmp_path / "nolimits.urdf"
    stripped.write_text(urdf.replace('velocity="3"', ""))
    no_limits = json.loads(json.dumps(result))
    no_limits["robot"]["urdf_path"] = str(stripped)
    (tmp_path / "nolimits.json").write_text(json.dumps(no_limits))
    assert main(["export", str(tmp_path / "nolimits.json"), "--out", str(tmp_path / "x.json")]) == 1
    err = capsys.readouterr().err
    assert "velocity" in err and "RARM_JOINT0" in err


def test_a_description_without_acceleration_limits_is_refused(exported, tmp_path, capsys):
    result, _ = exported["omms"]
    description = Path(result["robot"]["description"])
    doc = yaml.safe_load(description.read_text())
    doc.pop("acceleration_limits")
    doc["urdf"] = str((description.parent / doc["urdf"]).resolve())
    (tmp_path / "robot.yaml").write_text(yaml.safe_dump(doc))
    changed = json.loads(json.dumps(result))
    changed["robot"]["description"] = str(tmp_path / "robot.yaml")
    (tmp_path / "r.json").write_text(json.dumps(changed))
    assert main(["export", str(tmp_path / "r.json"), "--out", str(tmp_path / "x.json")]) == 1
    assert "acceleration_limits.right: missing" in capsys.readouterr().err


def test_sim_replays_on_the_trajectory_clock(exported, tmp_path):
    """The first 40 states of the O plan, timed and replayed: the replay
    takes the trajectory's time, not 0.05 s per state."""
    from tetherplan.sim import SimSettings, simulate

    result, _ = exported["omms"]
    short = dict(result, states=result["states"][:40])
    traj = time_parameterise(short)
    report = simulate(short, SimSettings(settle=0.2), trajectory=traj)
    assert report["clock"] == "trajectory" and report["totals"]["states_simulated"] == 40
    assert report["totals"]["simulated_seconds"] == pytest.approx(0.2 + traj["duration"], abs=0.01)
    assert traj["duration"] < 40 * 0.05
    assert report["totals"]["max_tracking_error_rad"] < 0.05
