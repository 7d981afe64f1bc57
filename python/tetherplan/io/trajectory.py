"""Trajectory files, format "tetherplan.trajectory/1": a plan timed for both
arms on one clock (`tetherplan export`), as JSON (everything) or CSV (one
row per sample: time, then every joint's position, velocity, acceleration).

JSON keys: `format`; `joint_names` (both arms, each arm's joints in order);
`arms` (arm -> its joint names); `times` (s, from 0); `positions`,
`velocities`, `accelerations` (one row per time, rad, rad/s, rad/s^2);
`state_times` (when the trajectory passes each of the result's states);
`limits` (`velocity`, `acceleration` per joint and the scales applied);
`measured` (the largest velocity and acceleration ratios to the limits and
the largest distance from the planned joint path, as the exporter found
them); `robot` (name, description, URDF); `source` (the result file and
its planner) and `summary` (the result's summary)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from ..errors import TaskError
from .versioned_json import read_versioned_json

FORMAT = "tetherplan.trajectory/1"
SERIES = ("positions", "velocities", "accelerations")
CSV_PREFIX = {"positions": "pos", "velocities": "vel", "accelerations": "acc"}


def write_trajectory(trajectory: dict, path, fmt: str = "json") -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if fmt == "json":
        path.write_text(json.dumps(trajectory, indent=1) + "\n")
    elif fmt == "csv":
        names = trajectory["joint_names"]
        with path.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["time"] + [f"{CSV_PREFIX[k]}:{n}" for k in SERIES for n in names])
            rows = np.column_stack([trajectory["times"]] + [np.asarray(trajectory[k]) for k in SERIES])
            w.writerows([f"{x:.9g}" for x in row] for row in rows)
    else:
        raise TaskError(f"trajectory format {fmt!r}: expected json or csv")
    return path


def read_trajectory(path) -> dict:
    """A JSON trajectory file, checked for what a replay relies on."""
    path = Path(path)
    data = read_versioned_json(path, "trajectory", FORMAT, hint=" (CSV files are for controllers)")
    times = np.asarray(data.get("times", []), dtype=float)
    if times.ndim != 1 or len(times) == 0 or np.any(np.diff(times) <= 0):
        raise TaskError(f"{path}: times: expected a non-empty increasing list")
    for key in SERIES:
        values = np.asarray(data.get(key, []), dtype=float)
        if values.shape != (len(times), len(data["joint_names"])):
            raise TaskError(f"{path}: {key}: expected {len(times)} rows of {len(data['joint_names'])} values")
    return data
