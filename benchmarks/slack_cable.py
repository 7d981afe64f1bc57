"""The fixed-end slack cable: how far each model of the cable beyond the
slider (S -> F) is from the simulated cable, over whole O+C plans of Table
II's trials (SPEC §6.4; `tetherplan.analysis.slack_deviation`). Each trial
is planned once with O+C (the straight model, which plans them) and
replayed in PyBullet; then, for the same motion, each model's cable is
compared with the simulated one: "plan" (the plan's own, Table II's
straight line), "catenary" (state by state), "laid" (laid along the
motion) and "rope" (carried through the motion as a rope). Per trial and
model: the lifted and the lying parts' largest, median and 90th percentile
deviations, the states over their bounds (0.03 m lifted, 0.05 m lying), the
same over the states whose simulated cable touches nothing but the table
("clear": where the robot, the tool or the box deflects the simulated
cable, no model that leaves them out can follow it, and a plan whose
carried cable touches them is refused), and the states whose cable touches
the trial's box, beside the simulation's.
Prints a table and writes JSON; numbers are reported, never asserted.

`--tasks fixed-bench` measures instead the plans the rope model itself
judged: the paper benchmarks' goal sequences with the fixed-end defaults
(`cable: {mode: fixed, slack_model: rope}`), O+C carrying the rope through
each plan and refusing one it does not keep clear; the "plan" row is then
the rope as planned.

    python benchmarks/slack_cable.py --trials 2 --out out/slack
    python benchmarks/slack_cable.py --tasks fixed-bench --out out/slack-rope
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import yaml

from tetherplan.analysis.slack_deviation import (LIFTED_BOUND_M, LYING_BOUND_M, deviations, model_cables,
                                                 replay_frames, summarise)
from tetherplan.paper import task_path
from tetherplan.paper.table2 import boxes_near_the_line, task_text
from tetherplan.paper.table2_boxes import cables_touching
from tetherplan.planners.registry import plan_task

MODELS = ("plan", "catenary", "laid", "rope")


def fixed_bench_text(number: int) -> str:
    """Paper benchmark `number`'s task with the fixed-end defaults, planned with the rope."""
    path = Path(task_path(number))
    body = yaml.safe_load(path.read_text())
    body["name"] = f"fixed-bench{number}-rope"
    body["cable"] = {"mode": "fixed", "slack_model": "rope"}
    if "goal_set" in body:
        body["goal_set"] = str((path.parent / body["goal_set"]).resolve())
    return yaml.safe_dump(body, sort_keys=False)


def trial_rows(index: int, box: dict | None, folder: Path, replay_states: int | None) -> list[dict]:
    """Trial `index` planned with O+C, replayed, and every model measured on
    its motion (`box` None: paper benchmark `index` with a fixed end)."""
    task = folder / f"trial{index:02d}.yaml"
    task.write_text(task_text(index, box) if box is not None else fixed_bench_text(index))
    started = time.perf_counter()
    result = plan_task(task, "omms+cmms", quiet=True)
    head = {"trial": index, "planned": result["summary"]["success"],
            "failure_reason": result["summary"]["failure_reason"], "planning_s": round(time.perf_counter() - started, 1)}
    if not head["planned"]:
        return [head]
    report, frames = replay_frames(result, replay_states)
    head.update({"states": len(result["states"]), "states_simulated": report["totals"]["states_simulated"],
                 "replay_fault": report["fault"], "sim_box_states": report["totals"]["contacts"].get("box", 0)})
    radius = float(result["cable"]["radius"])
    rows = []
    for model in MODELS:
        cables = model_cables(result, model)[:len(frames)]
        label = f"plan ({result['task']['cable'].get('slack_model')})" if model == "plan" else model
        measured = deviations(result, frames, model)
        clear = [r for r in measured if not report["states"][r["index"]]["contacts"]]
        rows.append({**head, "model": label, **summarise(measured),
                     **{f"clear_{k}": v for k, v in summarise(clear).items()},
                     "model_box_states": cables_touching(cables, box, radius) if box is not None else 0})
    return rows


def markdown(rows) -> str:
    lines = [f"| trial | model | states | lifted max / median / p90 (m) | over {LIFTED_BOUND_M} m | "
             f"lying max / median / p90 (m) | over {LYING_BOUND_M} m | clear states: lifted / lying max (m) | "
             "on the box: model / sim |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if not r["planned"]:
            lines.append(f"| {r['trial']} | - | no plan: {r['failure_reason'][:120]} | - | - | - | - | - | - |")
            continue
        part = {p: f"{r[f'max_{p}_m']} / {r[f'median_{p}_m']} / {r[f'p90_{p}_m']}" for p in ("lifted", "lying")}
        lines.append(f"| {r['trial']} | {r['model']} | {r['states_measured']} | {part['lifted']} | "
                     f"{r['lifted_over_bound_states']} | {part['lying']} | {r['lying_over_bound_states']} | "
                     f"{r['clear_states_measured']}: {r['clear_max_lifted_m']} / {r['clear_max_lying_m']} | "
                     f"{r['model_box_states']} / {r['sim_box_states']} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=2, help="Table II's first trials (default 2)")
    parser.add_argument("--tasks", choices=("table2", "fixed-bench"), default="table2",
                        help="Table II's trials, or the paper benchmarks with a fixed end planned with the rope")
    parser.add_argument("--replay-states", type=int, default=None, help="replay each plan's first states only")
    parser.add_argument("--out", default="out/slack", help="folder for slack_cable.json and slack_cable.md")
    args = parser.parse_args(argv)
    if args.trials < 1:
        parser.error(f"--trials: at least 1, got {args.trials}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tasks = enumerate(boxes_near_the_line(args.trials), start=1) if args.tasks == "table2" else \
            ((n, None) for n in range(1, 7))
        for index, box in tasks:
            for row in trial_rows(index, box, Path(tmp), args.replay_states):
                rows.append(row)
                print(json.dumps(row), flush=True)
    (out / "slack_cable.json").write_text(json.dumps({"rows": rows}, indent=1) + "\n")
    table = markdown(rows)
    (out / "slack_cable.md").write_text(table)
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
