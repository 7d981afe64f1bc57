"""Where Table II's boxes stand, and the geometry that judges them.

A trial's box is drawn where an unmanaged slack cable goes: O (which does
not manage the cable) plans the trial without a box, its plan is replayed
with the simulated cable, and the box is drawn over a point the simulated
cable passed through lower than the tallest box stands (O's sweep): the
box covers that point, taller than the cable was there, its size and yaw
otherwise uniform, and the simulated cable passes through it in at least
STATES_MET states of that replay. It is kept only if the task it makes is well posed: on
the table, clear of the cable at rest (O's hanging from T and O+C's
through the resting slider as modelled, and the simulated one) and of the
simulated cable at each goal, and clear of the tool at its start and
goals. On this task O's cable lies on the table from below the tool to F
and is dragged across it by a few centimetres only (lifted, it rises
clear), so a box that must miss the cable at rest stands at the edge of
where it is dragged. An unmanaged cable then meets the box in most
trials, as the paper's did (8 of 10).

The earlier drawing, near the line on the table from below a goal's tail
to F (`boxes_near_the_line`), stays for the slack-cable benchmark, whose
measurements are compared with runs made on its boxes."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from ..cable.laid import lying_height, resting_cable
from ..errors import PlanningError
from ..geometry.transforms import frame_along
from ..io.task import load_task
from ..planners.cell import build_cell
from ..world.scene import TABLE_TOP, TABLE_X, TABLE_Y

BOX_SIDE = (0.06, 0.12)        # m, each horizontal side
BOX_HEIGHT = (0.05, 0.10)      # m
ALONG = (0.2, 0.9)             # where on the line from below a goal's T to F (boxes_near_the_line)
SIDEWAYS = 0.08                # m, the largest offset across that line (boxes_near_the_line)
START_CLEARANCE = 0.03         # m between the box and the cable or the tool at rest and at the goals
TOOL_RADIUS = 0.03             # m around the tool's axis, the screwdriver's body and a margin
SWEEP_CELL = 0.01              # m, the side of the table cells O's sweep is counted in
OVER_THE_CABLE = 0.01          # m a box stands higher than the swept cable it covers
# m over the table top: lower than this, a box standing there can meet the cable
SWEEP_HEIGHT = BOX_HEIGHT[1] - OVER_THE_CABLE
MAX_DRAWS = 2000               # box draws per trial before it is given up as having no admissible box
# States of O's box-less replay whose simulated cable must pass through a
# box: one grazing its edge for a moment is not where the cable goes (with
# the box there, such a cable missed it in three trials of ten).
STATES_MET = 5


class NoAdmissibleBox(PlanningError):
    """No box drawn in the sweep was admissible (or the sweep was empty):
    the trial cannot be set up (the command reports it as a planning
    failure, by name)."""


def box_distance(points: np.ndarray, box: dict) -> np.ndarray:
    """Distance of each point (N, 3) to the (yawed) box, 0 inside."""
    c, s = np.cos(box["yaw"]), np.sin(box["yaw"])
    local = (np.asarray(points, float) - box["center"]) @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    outside = np.maximum(np.abs(local) - np.asarray(box["size"]) / 2, 0.0)
    return np.linalg.norm(outside, axis=-1)


def densify(polyline: np.ndarray, step: float = 0.005) -> np.ndarray:
    """Points every `step` or closer along a (K, 3) polyline."""
    line = np.asarray(polyline, float)
    points = [a + (b - a) * np.linspace(0.0, 1.0, max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1))[:, None]
              for a, b in zip(line[:-1], line[1:])]
    return np.vstack(points)


def cables_touching(cables, box: dict, radius: float) -> int:
    """How many of the cable polylines (with their radius) touch the box."""
    return sum(1 for cable in cables if box_distance(densify(np.asarray(cable, float)), box).min() < radius)


def on_table(box: dict) -> bool:
    """Every corner of the box's footprint on the table top."""
    c, s = np.cos(box["yaw"]), np.sin(box["yaw"])
    half = np.asarray(box["size"][:2]) / 2
    corners = np.array([[sx * half[0], sy * half[1]] for sx in (-1, 1) for sy in (-1, 1)]) @ np.array([[c, s], [-s, c]])
    xy = corners + box["center"][:2]
    return bool((xy[:, 0] >= TABLE_X[0]).all() and (xy[:, 0] <= TABLE_X[1]).all()
                and (xy[:, 1] >= TABLE_Y[0]).all() and (xy[:, 1] <= TABLE_Y[1]).all())


def start_geometry(task_text: str):
    """For the box-less trial task: points of the cable at rest as modelled
    (O's hanging from T, O+C's through the resting slider) and as each
    replay lays it out before it settles (a box across that layout would
    push the settling cable aside, and the trial would start elsewhere than
    the sweep it was drawn from), and of the tool axis at its start and at
    the goals, the goals' tail points, and F."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "base.yaml"
        path.write_text(task_text)
        task = load_task(path)
    cell = build_cell(task)
    tail = cell.tail_world(task.initial_tool_pose)
    through_slider = cell.cables_through(tail, task.slider_rest_position())[0]
    rest_pose = frame_along(task.slider_rest_position(), task.slider_rest_direction())
    floor = lying_height(TABLE_TOP, cell.cable_radius)
    anchor = np.asarray(task.cable.anchor, float)
    cables = [cell.hanging_cable(tail, task.cable.length), through_slider,
              resting_cable(np.stack([tail, anchor]), None, task.cable.length, anchor, floor),
              resting_cable(through_slider, rest_pose, task.cable.length, anchor, floor)]
    axes = []
    for pose in [task.initial_tool_pose] + [p for _, p in task.goals]:
        t, centre = cell.tail_world(pose), pose[:3, 3]
        axes.append(np.stack([t, 2 * centre - t]))   # tail to tip through the body centre
    goal_tails = np.array([cell.tail_world(p) for _, p in task.goals])
    return (np.vstack([densify(c) for c in cables]), np.vstack([densify(a) for a in axes]), goal_tails,
            np.asarray(task.cable.anchor, float))


def _random_box(rng, xy, least_height: float = BOX_HEIGHT[0]) -> dict:
    size = [float(rng.uniform(*BOX_SIDE)), float(rng.uniform(*BOX_SIDE)),
            float(rng.uniform(max(least_height, BOX_HEIGHT[0]), BOX_HEIGHT[1]))]
    return {"center": [round(float(xy[0]), 4), round(float(xy[1]), 4), round(TABLE_TOP + size[2] / 2, 4)],
            "size": [round(v, 4) for v in size], "yaw": round(float(rng.uniform(-np.pi / 2, np.pi / 2)), 4)}


def _admissible(box, cable_points, tool_points) -> bool:
    return (on_table(box) and box_distance(cable_points, box).min() > START_CLEARANCE
            and box_distance(tool_points, box).min() > TOOL_RADIUS + START_CLEARANCE)


def swept_cells(frames) -> np.ndarray:
    """(M, 3) the table cells (SWEEP_CELL square) the simulated cable passed
    through lower than SWEEP_HEIGHT over the table top, in any of `frames`
    ((K, 3) polylines), each cell once: its centre (x, y) and the least
    height over the table the cable had there. Counted once each, so that
    where the cable lay still for long does not outweigh where it was
    dragged."""
    points = np.vstack([densify(f, SWEEP_CELL / 2) for f in frames]) if len(frames) else np.zeros((0, 3))
    low = points[points[:, 2] < TABLE_TOP + SWEEP_HEIGHT]
    keys = np.floor(low[:, :2] / SWEEP_CELL).astype(np.int64)
    cells, which = np.unique(keys, axis=0, return_inverse=True)
    least = np.full(len(cells), np.inf)
    np.minimum.at(least, which.ravel(), low[:, 2] - TABLE_TOP)
    return np.column_stack([(cells + 0.5) * SWEEP_CELL, least])


def box_in_sweep(cells: np.ndarray, cable_points: np.ndarray, tool_points: np.ndarray, rng,
                 frames=None, radius: float = 0.0) -> dict:
    """A box over a cell of the sweep (uniform over the cells, then within
    the cell): the cell's point inside its footprint (uniform over where it
    can be), at least OVER_THE_CABLE higher than the cable was there, its
    sides and yaw uniform; the first admissible one that the swept cable
    (`frames`, if given, with its `radius`) passes through in at least
    STATES_MET of them; NoAdmissibleBox after MAX_DRAWS."""
    if not len(cells):
        raise NoAdmissibleBox("O's simulated cable never came within "
                              f"{SWEEP_HEIGHT} m of the table: there is no sweep to draw a box in")
    for drawn in range(1, MAX_DRAWS + 1):
        x, y, height = cells[rng.integers(len(cells))]
        point = np.array([x, y]) + rng.uniform(-SWEEP_CELL / 2, SWEEP_CELL / 2, 2)
        box = _random_box(rng, point, height + OVER_THE_CABLE)
        # Shift the box so that the point lies anywhere in its footprint.
        c, s = np.cos(box["yaw"]), np.sin(box["yaw"])
        offset = rng.uniform(-0.5, 0.5, 2) * np.asarray(box["size"][:2])
        centre = point + np.array([[c, -s], [s, c]]) @ offset
        box["center"][:2] = [round(float(centre[0]), 4), round(float(centre[1]), 4)]
        if not _admissible(box, cable_points, tool_points):
            continue
        met = None if frames is None else cables_touching(frames, box, radius)
        if met is None or met >= STATES_MET:
            return {**box, "draw": drawn, "over": [round(float(point[0]), 4), round(float(point[1]), 4)],
                    **({} if met is None else {"swept_states_met": met})}
    raise NoAdmissibleBox(f"none of {MAX_DRAWS} boxes drawn over O's sweep ({len(cells)} cells of "
                          f"{SWEEP_CELL} m) stands clear of the cable and the tool at rest and at the goals"
                          + ("" if frames is None else f" and meets the swept cable in {STATES_MET} states"))


def boxes_near_the_line(count: int, seed: int, task_text: str) -> list[dict]:
    """`count` admissible boxes near the line on the table from below a
    goal's tail to F (the slack-cable benchmark's boxes), drawn in order
    from one seeded stream."""
    cable_points, tool_points, goal_tails, anchor = start_geometry(task_text)
    rng = np.random.default_rng(seed)
    boxes, drawn = [], 0
    while len(boxes) < count:
        drawn += 1
        if drawn > 1000 * count:
            raise NoAdmissibleBox("no admissible box position found on the table")
        start = goal_tails[rng.integers(len(goal_tails)), :2]
        line = anchor[:2] - start
        across = np.array([-line[1], line[0]]) / np.linalg.norm(line)
        xy = start + rng.uniform(*ALONG) * line + rng.uniform(-SIDEWAYS, SIDEWAYS) * across
        box = _random_box(rng, xy)
        if _admissible(box, cable_points, tool_points):
            box["draw"] = drawn
            boxes.append(box)
    return boxes
