"""The paper's Table II: the balancer-less cable kept off a box. The cable's
far end is fixed at a corner F of the table; the tool starts standing at its
rest pose and visits two goals; a box stands at a seeded random place on
the table. O and O+C plan each trial; each plan is judged twice, by the
planner's own cable model (the polylines in the result: straight T -> F
for O, T -> S -> F straight for O+C) and by the PyBullet replay with the
simulated cable (did any cable segment touch the box?). The paper judged
O's cable by execution only, since no straight line models a slack cable.

A box is drawn where a slack cable would pass: its centre near the line on
the table from below one of the goals' tail points to F (a uniform point of
that line's middle, a uniform sideways offset), its size and yaw uniform.
It is kept only if the task it makes is well posed: the box on the table,
clear of the cable at rest (both the O cable hanging from T and the O+C
cable through the resting slider) and of the tool at its start and goals.
Whether a planner then keeps the cable off it is what the trial measures."""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from ..analysis.sweep import run_trials
from ..io.result import write_result
from ..io.task import load_task
from ..planners.cell import build_cell
from ..planners.registry import plan_task
from ..sim import simulate
from ..verify.check import check_result
from ..world.scene import TABLE_TOP, TABLE_X, TABLE_Y
from . import GOALS

SEED = 7                       # the box positions
TRIALS = 10
QUICK_TRIALS = 1
# --quick replays this many states of each plan: the tests check the
# pipeline, not the whole motion (a full O+C plan is ~100 simulated seconds).
QUICK_REPLAY_STATES = 300
# F: the table's far right corner. From the near corners (the default F)
# the cable to the resting slider crosses the arm on that side.
FIXED_END = [0.79, -0.45, 0.907]
# 1.1 m: about 0.1 m more than the resting slider's straight line to F
# needs, the least the simulated cable laid out of the slider's bore and
# over its lip reaches F with (the default 1.5 m would hang from the slider
# straight down past the tool).
CABLE_LENGTH = 1.1
# The planner models the cable beyond the held slider as the straight line
# to F, as the paper did for this experiment: with the length kept, the
# catenary of the slack hangs steeply from the resting slider past the
# right hand and O+C refuses most starts; the straight line is what the
# paper's planner avoided obstacles with, and the replay judges the real
# cable either way.
SLACK_MODEL = "straight"
GOAL_NUMBERS = (1, 3)          # tip down and low, then tip left: the slack cable sweeps the table
BOX_SIDE = (0.06, 0.12)        # m, each horizontal side
BOX_HEIGHT = (0.05, 0.10)      # m
ALONG = (0.2, 0.9)             # where on the line from below a goal's T to F
SIDEWAYS = 0.08                # m, the largest offset across that line
START_CLEARANCE = 0.03         # m between the box and the cable or the tool at rest and at the goals
TOOL_RADIUS = 0.03             # m around the tool's axis, the screwdriver's body and a margin
PAPER_TABLE_II = {"omms": {"success": 2, "collisions": 8},
                  "omms+cmms": {"success": 7, "collisions": 3, "mean_acc_deg": 6.81}}
PLANNERS = ("omms", "omms+cmms")


def catalogue_goals(numbers=GOAL_NUMBERS) -> list[dict]:
    goals = yaml.safe_load(GOALS.read_text())["goals"]
    return [{"name": goals[n - 1]["name"], "position": goals[n - 1]["position"],
             "rotation": goals[n - 1]["rotation"]} for n in numbers]


def task_text(index: int, box: dict | None) -> str:
    """A trial's task file: balancer-less (F, the cable's length and
    model above), the two goals inline, the box."""
    body = {"format": "tetherplan.task/1", "name": f"table2-trial{index:02d}",
            "description": "Table II trial: balancer-less, a box at a seeded random place",
            "cable": {"mode": "fixed", "anchor": FIXED_END, "length": CABLE_LENGTH, "slack_model": SLACK_MODEL},
            "goals": catalogue_goals(), "seed": index}
    if box is not None:
        body["obstacles"] = [{"name": "box", "type": "box", "center": box["center"], "size": box["size"],
                              "yaw": box["yaw"]}]
    return yaml.safe_dump(body, sort_keys=False, default_flow_style=None)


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


def model_touches(result: dict, box: dict) -> int:
    """States whose modelled cable (the result's polyline, with its radius) touches the box."""
    return cables_touching([s["cable"] for s in result["states"]], box, float(result["cable"]["radius"]))


def _start_geometry():
    """Points of the cable at rest (O's hanging from T, O+C's through the
    resting slider) and of the tool axis at its start and at the goals."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "base.yaml"
        path.write_text(task_text(0, None))
        task = load_task(path)
    cell = build_cell(task)
    tail = cell.tail_world(task.initial_tool_pose)
    cables = [cell.hanging_cable(tail, task.cable.length), cell.cables_through(tail, task.slider_rest_position())[0]]
    axes = []
    for pose in [task.initial_tool_pose] + [p for _, p in task.goals]:
        t, centre = cell.tail_world(pose), pose[:3, 3]
        axes.append(np.stack([t, 2 * centre - t]))   # tail to tip through the body centre
    goal_tails = np.array([cell.tail_world(p) for _, p in task.goals])
    return (np.vstack([densify(c) for c in cables]), np.vstack([densify(a) for a in axes]), goal_tails,
            np.asarray(task.cable.anchor, float))


def on_table(box: dict) -> bool:
    """Every corner of the box's footprint on the table top."""
    c, s = np.cos(box["yaw"]), np.sin(box["yaw"])
    half = np.asarray(box["size"][:2]) / 2
    corners = np.array([[sx * half[0], sy * half[1]] for sx in (-1, 1) for sy in (-1, 1)]) @ np.array([[c, s], [-s, c]])
    xy = corners + box["center"][:2]
    return bool((xy[:, 0] >= TABLE_X[0]).all() and (xy[:, 0] <= TABLE_X[1]).all()
                and (xy[:, 1] >= TABLE_Y[0]).all() and (xy[:, 1] <= TABLE_Y[1]).all())


def sample_boxes(count: int, seed: int = SEED) -> list[dict]:
    """`count` admissible boxes, drawn in order from one seeded stream."""
    cable_points, tool_points, goal_tails, anchor = _start_geometry()
    rng = np.random.default_rng(seed)
    boxes, drawn = [], 0
    while len(boxes) < count:
        drawn += 1
        if drawn > 1000 * count:
            raise RuntimeError("no admissible box position found on the table")
        start = goal_tails[rng.integers(len(goal_tails)), :2]
        line = anchor[:2] - start
        across = np.array([-line[1], line[0]]) / np.linalg.norm(line)
        xy = start + rng.uniform(*ALONG) * line + rng.uniform(-SIDEWAYS, SIDEWAYS) * across
        size = [float(rng.uniform(*BOX_SIDE)), float(rng.uniform(*BOX_SIDE)), float(rng.uniform(*BOX_HEIGHT))]
        box = {"center": [round(float(xy[0]), 4), round(float(xy[1]), 4), round(TABLE_TOP + size[2] / 2, 4)],
               "size": [round(v, 4) for v in size], "yaw": round(float(rng.uniform(-np.pi / 2, np.pi / 2)), 4)}
        if (on_table(box) and box_distance(cable_points, box).min() > START_CLEARANCE
                and box_distance(tool_points, box).min() > TOOL_RADIUS + START_CLEARANCE):
            box["draw"] = drawn
            boxes.append(box)
    return boxes


def run_trial(index: int, box: dict, folder: Path, replay_states: int | None = None) -> list[dict]:
    """Plan the trial with O and O+C, check, judge by the model and replay
    (the first `replay_states` states only, if given)."""
    task = folder / f"trial{index:02d}.yaml"
    task.write_text(task_text(index, box))
    rows = []
    for planner in PLANNERS:
        started = time.perf_counter()
        result = plan_task(task, planner, quiet=True)
        seconds = time.perf_counter() - started
        s = result["summary"]
        row = {"trial": index, "planner": planner, "box": box, "planned": s["success"],
               "failure_reason": s["failure_reason"], "planning_time": round(seconds, 3),
               "max_acc_deg": s["max_acc_deg"], "mean_acc_deg": s["mean_acc_deg"]}
        if s["success"]:
            write_result(result, folder / f"trial{index:02d}-{planner}.json")
            row["check_ok"] = check_result(result).ok
            row["model_states_touching_box"] = model_touches(result, box)
            report = simulate(result if replay_states is None else
                              dict(result, states=result["states"][:replay_states]))
            row.update({"sim_ok": report["ok"], "sim_fault": report["fault"],
                        "sim_states": report["totals"]["states_simulated"], "states": len(result["states"]),
                        "sim_states_touching_box": report["totals"]["contacts"].get("box", 0)})
        rows.append(row)
    return rows


def judge(row: dict) -> dict:
    """A trial's outcome for one planner: a collision is any cable-box
    contact in the replay; a success is a plan replayed to its end without
    a fault and without touching the box. With the model alone: the same
    from the result's polylines."""
    planned = row["planned"]
    sim_touch = planned and row.get("sim_states_touching_box", 0) > 0
    sim_done = planned and row.get("sim_ok", False)
    model_touch = planned and row["model_states_touching_box"] > 0
    return {"collision": bool(sim_touch), "success": bool(sim_done and not sim_touch),
            "model_collision": bool(model_touch), "model_success": bool(planned and not model_touch)}


def summarise(rows) -> dict:
    out = {}
    for planner in PLANNERS:
        mine = [r for r in rows if r["planner"] == planner]
        verdicts = [judge(r) for r in mine]
        entry = {"trials": len(mine), "planned": sum(r["planned"] for r in mine),
                 "success": sum(v["success"] for v in verdicts), "collisions": sum(v["collision"] for v in verdicts),
                 "model_success": sum(v["model_success"] for v in verdicts),
                 "model_collisions": sum(v["model_collision"] for v in verdicts),
                 "sim_faults": sum(1 for r in mine if r["planned"] and not r.get("sim_ok", False))}
        if planner == "omms+cmms":
            means = [r["mean_acc_deg"] for r in mine if r["planned"]]
            entry["mean_acc_deg"] = float(np.mean(means)) if means else None
        out[planner] = entry
    return out


def table2_markdown(summary, rows) -> str:
    label = {"omms": "O", "omms+cmms": "O+C"}
    lines = ["| planner | planned | success (sim) | collisions (sim) | success (model) | collisions (model) | "
             "sim faults | mean A_cc (deg) | paper success / collisions |", "|---|---|---|---|---|---|---|---|---|"]
    for planner in PLANNERS:
        e, p = summary[planner], PAPER_TABLE_II[planner]
        acc = "-" if e.get("mean_acc_deg") is None else f"{e['mean_acc_deg']:.2f}"
        paper = f"{p['success']} / {p['collisions']}" + (f", {p['mean_acc_deg']}" if "mean_acc_deg" in p else "")
        lines.append(f"| {label[planner]} | {e['planned']}/{e['trials']} | {e['success']} | {e['collisions']} | "
                     f"{e['model_success']} | {e['model_collisions']} | {e['sim_faults']} | {acc} | {paper} |")
    lines += ["", "| trial | box centre (m) | size (m) | yaw | planner | planned | box states model / sim | replayed |",
              "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        b = r["box"]
        replayed = f"{r['sim_states']}/{r['states']}" if "sim_states" in r else "-"
        touches = (f"{r['model_states_touching_box']} / {r.get('sim_states_touching_box', '-')}" if r["planned"]
                   else "-")
        lines.append(f"| {r['trial']} | {b['center'][:2]} | {b['size']} | {b['yaw']:.2f} | {label[r['planner']]} | "
                     f"{'yes' if r['planned'] else 'no: ' + str(r['failure_reason'])} | {touches} | {replayed} |")
    return "\n".join(lines) + "\n"


def reproduce_table2(out, quick: bool = False, progress=None, ray: str | None = None) -> dict:
    out = Path(out)
    folder = out / "table2"
    folder.mkdir(parents=True, exist_ok=True)
    count = QUICK_TRIALS if quick else TRIALS
    replay = QUICK_REPLAY_STATES if quick else None
    trials = [(index, box, folder, replay) for index, box in enumerate(sample_boxes(count), start=1)]
    rows = [row for trial in run_trials(run_trial, trials, ray=ray, progress=progress) for row in trial]
    summary = summarise(rows)
    table = {"format": "tetherplan.table2/1", "seed": SEED, "quick": quick, "goals": list(GOAL_NUMBERS),
             **summary, "paper": PAPER_TABLE_II, "trials": rows}
    (out / "table2.json").write_text(json.dumps(table, indent=1) + "\n")
    (out / "table2.md").write_text(table2_markdown(summary, rows))
    return table
