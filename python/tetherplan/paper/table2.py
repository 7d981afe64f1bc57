"""The paper's Table II: the balancer-less cable kept off a box. The cable's
far end is fixed at a corner F of the table; the tool starts standing at its
rest pose and visits two goals; a box stands on the table where O's cable
goes. O and O+C plan each trial; each plan is judged twice, by the
planner's own cable model (the polylines in the result: straight T -> F
for O, T -> S -> F straight for O+C) and by the PyBullet replay with the
simulated cable (did any cable segment touch the box?). The paper judged
O's cable by execution only, since no straight line models a slack cable.

Each trial's box is drawn where an unmanaged slack cable goes, in the
sweep of O's simulated cable over the table (table2_boxes.py), clear of
the cable and the tool at rest and at the goals. Whether a planner then
keeps the cable off it is what the trial measures."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import yaml

from ..analysis.slack_deviation import replay_frames
from ..analysis.sweep import run_trials
from ..io.result import write_result
from ..planners.registry import plan_task
from ..sim import simulate
from ..verify.check import check_result
from . import GOALS
from .table2_boxes import NoAdmissibleBox, box_in_sweep, cables_touching, densify, start_geometry, swept_cells
from .table2_boxes import boxes_near_the_line as near_the_line

SEED = 7                       # the boxes' draws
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
            "description": "Table II trial: balancer-less, a box where O's simulated cable sweeps the table",
            "cable": {"mode": "fixed", "anchor": FIXED_END, "length": CABLE_LENGTH, "slack_model": SLACK_MODEL},
            "goals": catalogue_goals(), "seed": index}
    if box is not None:
        body["obstacles"] = [{"name": "box", "type": "box", "center": box["center"], "size": box["size"],
                              "yaw": box["yaw"]}]
    return yaml.safe_dump(body, sort_keys=False, default_flow_style=None)


def model_touches(result: dict, box: dict) -> int:
    """States whose modelled cable (the result's polyline, with its radius) touches the box."""
    return cables_touching([s["cable"] for s in result["states"]], box, float(result["cable"]["radius"]))


def boxes_near_the_line(count: int, seed: int = SEED) -> list[dict]:
    """The slack-cable benchmark's boxes (table2_boxes.boxes_near_the_line)."""
    return near_the_line(count, seed, task_text(0, None))


def _goal_states(result: dict) -> list[int]:
    """The first state at each goal of the result's task (the tool's
    position within 1 mm of the goal's)."""
    at = []
    positions = np.array([np.asarray(s["tool_pose"], float)[:3, 3] for s in result["states"]])
    for goal in result["task"]["goals"]:
        near = np.flatnonzero(np.linalg.norm(positions - goal["position"], axis=1) < 1e-3)
        at += [int(near[0])] if len(near) else []
    return at


def trial_box(index: int, folder: Path, replay_states: int | None = None) -> dict:
    """Trial `index`'s box, drawn in the sweep of O's simulated cable
    (table2_boxes): O plans the trial without a box, and its plan (the
    first `replay_states` states, if given) is replayed. The box carries
    how many sweep cells it was drawn from."""
    text = task_text(index, None)
    task = folder / f"trial{index:02d}-without-box.yaml"
    task.write_text(text)
    result = plan_task(task, "omms", quiet=True)
    if not result["summary"]["success"]:
        raise NoAdmissibleBox(f"Table II trial {index}: O did not plan the trial without a box, so it has no "
                              f"sweep to draw the box in ({result['summary']['failure_reason']})")
    report, frames = replay_frames(result, replay_states)
    cells = swept_cells(frames)
    rest, tool, _, _ = start_geometry(text)
    # The simulated cable at rest and where the tool reaches each goal as
    # well as the modelled one at rest (the modelled cable hanging from a
    # goal's tail lies where the simulated one, left lying, never goes).
    clear_of = np.vstack([rest] + [densify(frames[i]) for i in [0] + _goal_states(result) if i < len(frames)])
    try:
        box = box_in_sweep(cells, clear_of, tool, np.random.default_rng([SEED, index]), frames,
                           float(result["cable"]["radius"]))
    except NoAdmissibleBox as exc:
        raise NoAdmissibleBox(f"Table II trial {index}: {exc}") from None
    return {**box, "sweep_cells": int(len(cells)), "sweep_states": int(report["totals"]["states_simulated"])}


def run_trial(index: int, folder: Path, replay_states: int | None = None) -> list[dict]:
    """Draw the trial's box (trial_box), plan the trial with O and O+C,
    check, judge by the model and replay (the first `replay_states` states
    only, if given)."""
    box = trial_box(index, folder, replay_states)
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
    trials = [(index, folder, replay) for index in range(1, count + 1)]
    rows = [row for trial in run_trials(run_trial, trials, ray=ray, progress=progress) for row in trial]
    summary = summarise(rows)
    table = {"format": "tetherplan.table2/1", "seed": SEED, "quick": quick, "goals": list(GOAL_NUMBERS),
             **summary, "paper": PAPER_TABLE_II, "trials": rows}
    (out / "table2.json").write_text(json.dumps(table, indent=1) + "\n")
    (out / "table2.md").write_text(table2_markdown(summary, rows))
    return table
