"""Workspace analysis (SPEC §8, the paper's §III-B): where both hands reach,
and how well the slider hand works around the balancer.

- Reachability: a grid (0.05 m) over a box that covers both arms' reach; a
  cell is reachable by an arm when IK succeeds for at least one of
  HAND_ORIENTATIONS. Ω = cells both arms reach; per (x, y) the number of
  z cells in Ω, ranked.
- Expected manipulability: the slider at p (upright, its bore vertical); for
  slider grasp of the left hand (64 spread over its database) with an IK
  solution, Yoshikawa's
  measure times the joint-limit penalty (docs/kinematics.md); M(p) their
  mean, G(p) their count. The radius about the reference point within which
  M >= 0.8 M_p and G >= 0.5 G_p everywhere on the grid.

Every grid is one IK batch per (arm, orientation) or per chunk of points,
run on two threads (the core releases the GIL)."""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..grasps.database import grasp_database
from ..model.robot import Robot
from ..world.objects import load_object
from .sweep import run_trials

REFERENCE = (0.40, 0.0, 1.45)          # the paper's reference point near the balancer
M_FRACTION, G_FRACTION = 0.8, 0.5
MAX_RADIUS = 0.30                      # m, the largest sphere examined
IK_ATTEMPTS = 20                       # restarts per target (unreachable cells cost this many)
POINT_CHUNK = 64                       # points per IK batch of the slider grasps
GRASP_SAMPLE = 64                      # slider grasps tried per point: evenly spread over the database


def _frame(approach, x_hint) -> np.ndarray:
    z = np.asarray(approach, float) / np.linalg.norm(approach)
    x = np.asarray(x_hint, float) - (np.asarray(x_hint, float) @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


# TCP orientations tried at every cell (the TCP z axis is the approach
# direction): down, forward, left, right, forward and down, forward and up.
HAND_ORIENTATIONS = {
    "down": _frame([0, 0, -1], [1, 0, 0]),
    "forward": _frame([1, 0, 0], [0, 0, -1]),
    "left": _frame([0, 1, 0], [0, 0, -1]),
    "right": _frame([0, -1, 0], [0, 0, -1]),
    "forward_down": _frame([1, 0, -1], [0, 1, 0]),
    "forward_up": _frame([1, 0, 1], [0, 1, 0]),
}


@dataclass
class Box:
    lo: tuple = (-0.20, -0.80, 0.60)
    hi: tuple = (0.90, 0.80, 2.10)
    step: float = 0.05

    def axes(self):
        return [np.round(np.arange(a, b + 1e-9, self.step), 6) for a, b in zip(self.lo, self.hi)]


def _poses(points: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    poses = np.tile(np.eye(4), (len(points), 1, 1))
    poses[:, :3, :3] = rotation
    poses[:, :3, 3] = points
    return poses


_ROBOTS: dict[str, Robot] = {}


def _robot(description: str) -> Robot:
    """A Ray worker's robot, loaded once per process from its description."""
    if description not in _ROBOTS:
        _ROBOTS[description] = Robot.load(Path(description))
    return _ROBOTS[description]


def reach_job(robot: Robot | str, arm: str, orientation: str, points: np.ndarray) -> np.ndarray:
    """Which points the arm reaches with one hand orientation (one IK batch)."""
    robot = _robot(robot) if isinstance(robot, str) else robot
    q = robot.ik_batch(arm, _poses(points, HAND_ORIENTATIONS[orientation]), seeds=robot.home(arm), rng_seed=1,
                       max_attempts=IK_ATTEMPTS)
    return ~np.isnan(q).any(axis=1)


def _map(robot: Robot, job, arguments, progress, threads: int, ray: str | None) -> list:
    """job(robot, *a) for each a, in order: on threads in this process (the
    core releases the GIL), or as Ray tasks that load the robot themselves."""
    if ray is not None:
        return run_trials(job, [(str(robot.description.path), *a) for a in arguments], ray=ray, progress=progress)
    out = []
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for value in pool.map(lambda a: job(robot, *a), arguments):
            out.append(value)
            if progress:
                progress(1)
    return out


def reachability(robot: Robot, box: Box, progress=None, threads: int = 2, ray: str | None = None) -> dict:
    """Per arm, a boolean grid (nx, ny, nz): IK succeeds for some hand orientation."""
    xs, ys, zs = box.axes()
    points = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), axis=-1).reshape(-1, 3)
    jobs = [(arm, name) for arm in robot.arms for name in HAND_ORIENTATIONS]
    reach = {arm: np.zeros(len(points), bool) for arm in robot.arms}
    for (arm, _), ok in zip(jobs, _map(robot, reach_job, [(a, n, points) for a, n in jobs], progress, threads,
                                        ray)):
        reach[arm] |= ok
    shape = (len(xs), len(ys), len(zs))
    return {arm: r.reshape(shape) for arm, r in reach.items()}


def column_ranking(both: np.ndarray, xs, ys):
    """(x, y, count) rows, most z cells first (ties: nearer the robot's axis first, then x, then y)."""
    counts = both.sum(axis=2)
    rows = [(float(x) + 0.0, float(y) + 0.0, int(counts[i, j])) for i, x in enumerate(xs) for j, y in enumerate(ys)]
    return sorted(rows, key=lambda r: (-r[2], abs(r[1]), r[0], r[1]))


def manipulability_job(robot: Robot | str, arm: str, slider: np.ndarray, grasps_tcp_in_slider: np.ndarray):
    """(mean penalised manipulability over the feasible grasps, feasible
    grasp count) per slider pose of one chunk (one IK batch)."""
    robot = _robot(robot) if isinstance(robot, str) else robot
    k = len(grasps_tcp_in_slider)
    tcp = np.einsum("pij,gjk->pgik", slider, grasps_tcp_in_slider).reshape(-1, 4, 4)
    q = robot.ik_batch(arm, tcp, seeds=robot.home(arm), rng_seed=2, max_attempts=IK_ATTEMPTS)
    ok = ~np.isnan(q).any(axis=1)
    m = np.zeros(len(q))
    if ok.any():
        m[ok] = robot.manipulability_batch(arm, q[ok], penalized=True)
    ok, m = ok.reshape(len(slider), k), m.reshape(len(slider), k)
    g = ok.sum(axis=1)
    return np.where(g > 0, m.sum(axis=1) / np.maximum(g, 1), 0.0), g


def slider_manipulability(robot: Robot, points: np.ndarray, grasps_tcp_in_slider: np.ndarray, arm: str = "left",
                          progress=None, threads: int = 2, chunk: int | None = None, ray: str | None = None):
    """(M, G) per point: the slider upright at each point, every grasp tried."""
    n, chunk = len(points), chunk or POINT_CHUNK
    slider = _poses(points, np.eye(3))
    chunks = [list(range(a, min(a + chunk, n))) for a in range(0, n, chunk)]
    M, G = np.zeros(n), np.zeros(n, int)
    solved = _map(robot, manipulability_job, [(arm, slider[rows], grasps_tcp_in_slider) for rows in chunks],
                  progress, threads, ray)
    for rows, (mean, g) in zip(chunks, solved):
        M[rows], G[rows] = mean, g
    return M, G


def sphere_radius(points, M, G, reference, M_p, G_p, step) -> float:
    """The largest radius (a multiple of the step) about the reference within
    which every grid point has M >= 0.8 M_p and G >= 0.5 G_p."""
    distance = np.linalg.norm(points - np.asarray(reference), axis=1)
    good = (M >= M_FRACTION * M_p) & (G >= G_FRACTION * G_p)
    radius = 0.0
    for r in np.arange(step, MAX_RADIUS + 1e-9, step):
        inside = distance <= r + 1e-9
        if not good[inside].all():
            break
        radius = float(r)
    return radius


def slider_grasp_sample(robot: Robot, arm: str = "left", count: int = GRASP_SAMPLE):
    """(count, 4, 4) TCP-in-slider grasps spread evenly over the arm's slider
    grasp database, and the database's size."""
    database = grasp_database(load_object("slider"), robot, arm).tcp_in_object
    picked = np.unique(np.linspace(0, len(database) - 1, min(count, len(database))).astype(int))
    return database[picked], int(len(database))


def analyse(robot: Robot, box: Box | None = None, progress=None, ray: str | None = None) -> dict:
    """The whole study; its IK batches as Ray tasks when `ray` is given."""
    box = box or Box()
    xs, ys, zs = box.axes()
    reach = reachability(robot, box, progress, ray=ray)
    both = reach["right"] & reach["left"] if {"right", "left"} <= set(reach) else next(iter(reach.values()))
    ranking = column_ranking(both, xs, ys)
    grasps, database_size = slider_grasp_sample(robot)
    cube = _sphere_grid(box)
    M, G = slider_manipulability(robot, cube, grasps, progress=progress, ray=ray)
    at_reference = int(np.argmin(np.linalg.norm(cube - np.asarray(REFERENCE), axis=1)))
    M_p, G_p = float(M[at_reference]), int(G[at_reference])
    # The slice through the reference point over the box, for the heat maps.
    slice_points = np.stack(np.meshgrid(xs, ys, [REFERENCE[2]], indexing="ij"), axis=-1).reshape(-1, 3)
    M_slice, G_slice = slider_manipulability(robot, slice_points, grasps, progress=progress, ray=ray)
    best = ranking[0]
    return {
        "format": "tetherplan.workspace/1",
        "robot": robot.name,
        "grid": {"lo": list(box.lo), "hi": list(box.hi), "step": box.step, "x": xs.tolist(), "y": ys.tolist(),
                 "z": zs.tolist()},
        "hand_orientations": {name: r.tolist() for name, r in HAND_ORIENTATIONS.items()},
        "ik_attempts": IK_ATTEMPTS,
        "reachable_cells": {arm: int(r.sum()) for arm, r in reach.items()},
        "omega_cells": int(both.sum()),
        "best_xy": [best[0], best[1]],
        "best_count": best[2],
        "columns": [list(r) for r in ranking],
        "reference": list(REFERENCE),
        "slider_grasps": int(len(grasps)),
        "slider_grasp_database": database_size,
        "M_p": M_p,
        "G_p": G_p,
        "sphere_radius": sphere_radius(cube, M, G, REFERENCE, M_p, G_p, box.step),
        "sphere_points": [[*map(float, p), float(m), int(g)] for p, m, g in zip(cube, M, G)],
        "slice": {"z": REFERENCE[2], "M": M_slice.reshape(len(xs), len(ys)).tolist(),
                  "G": G_slice.reshape(len(xs), len(ys)).tolist()},
    }


def _sphere_grid(box: Box) -> np.ndarray:
    """The reference point and every grid point within MAX_RADIUS of it."""
    offsets = np.arange(-MAX_RADIUS, MAX_RADIUS + 1e-9, box.step)
    cube = np.stack(np.meshgrid(offsets, offsets, offsets, indexing="ij"), axis=-1).reshape(-1, 3)
    return cube[np.linalg.norm(cube, axis=1) <= MAX_RADIUS + 1e-9] + np.asarray(REFERENCE)


def jobs(robot: Robot, box: Box) -> int:
    """Progress units of `analyse`: its IK batches."""
    xs, ys, _ = box.axes()
    chunks = lambda n: int(np.ceil(n / POINT_CHUNK))
    return len(robot.arms) * len(HAND_ORIENTATIONS) + chunks(len(_sphere_grid(box))) + chunks(len(xs) * len(ys))


def write_outputs(analysis: dict, out) -> Path:
    """workspace.json and three heat maps (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "workspace.json").write_text(json.dumps(analysis, indent=1) + "\n")
    xs, ys = np.asarray(analysis["grid"]["x"]), np.asarray(analysis["grid"]["y"])
    counts = np.zeros((len(xs), len(ys)))
    for x, y, n in analysis["columns"]:
        counts[int(np.argmin(np.abs(xs - x))), int(np.argmin(np.abs(ys - y)))] = n
    maps = [("columns.png", counts, "reachable z cells in both arms' workspace", "cells"),
            ("manipulability_slice.png", np.asarray(analysis["slice"]["M"]),
             f"expected manipulability M at z = {analysis['slice']['z']}", "M"),
            ("grasps_slice.png", np.asarray(analysis["slice"]["G"]),
             f"IK-feasible slider grasps G at z = {analysis['slice']['z']}", "G")]
    step = analysis["grid"]["step"]
    for name, grid, title, label in maps:
        fig, ax = plt.subplots(figsize=(6, 5))
        image = ax.imshow(grid.T, origin="lower", cmap="viridis",
                          extent=[xs[0] - step / 2, xs[-1] + step / 2, ys[0] - step / 2, ys[-1] + step / 2])
        fig.colorbar(image, ax=ax, label=label)
        ax.plot(*analysis["reference"][:2], "r+", markersize=12, label="reference")
        if name == "columns.png":
            ax.plot(*analysis["best_xy"], "wx", markersize=10, label="best")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(title, fontsize=10)
        ax.legend(loc="upper right", fontsize=8)
        fig.tight_layout()
        fig.savefig(out / name, dpi=100)
        plt.close(fig)
    return out
