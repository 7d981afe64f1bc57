"""Regrasps through table placements on fixed-end random tasks that no single
grasp can do: random 3-goal tasks (tetherplan.analysis.random_tasks, any
number of common grasps) with the cable's end fixed at the table's far right
corner, kept where O without regrasps (planner.regrasp: false) fails. On
each, O with regrasps, O+C with regrasps and H (the handover baseline):
success, max and mean A_cc, regrasps, handovers, planning time, the
checker's verdict, and with --sim the replay's verdict and how far a placed
tool moved (plans with placements). Prints a table and writes JSON and Markdown; numbers are
reported, never asserted."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tetherplan.analysis.random_tasks import RandomTaskSpace, random_tasks
from tetherplan.io.task import task_from_dict
from tetherplan.planners.registry import plan_task
from tetherplan.verify.check import check_result

LABELS = {"omms": "O", "omms+cmms": "O+C", "handover": "H"}
# The fixed end and cable of the paper's Table II set-up (paper/table2.py):
# F at the table's far right corner, 1.1 m, straight beyond the slider.
CABLE = {"mode": "fixed", "anchor": [0.79, -0.45, 0.907], "length": 1.1, "slack_model": "straight"}
BASE = {"format": "tetherplan.task/1", "cable": CABLE,
        "goals": [{"position": [0.45, 0.0, 1.19], "quaternion": [0, 0, 0, 1]}]}


def regrasp_tasks(count: int, seed: int, draws: int = 200):
    """Up to `count` tasks of the seed on which O without regrasps fails."""
    kept = []
    for task, common in random_tasks(draws, seed=seed, base=BASE, space=RandomTaskSpace(min_common_grasps=0),
                                     max_draws=20 * draws):
        data = task.to_dict()
        data["planner"] = {**data["planner"], "regrasp": False}
        if not plan_task(task_from_dict(data, name=task.name), "omms")["summary"]["success"]:
            kept.append((task, common))
            if len(kept) == count:
                break
    return kept


# States replayed after the last rest with --sim-through-rests: the lift
# off the table, after which nothing bears on the placed tool.
AFTER_THE_LAST_REST = 40


def trial(task, planner, sim=False, through_rests=False) -> dict:
    """One plan, checked, and with `sim` replayed (with `through_rests`
    only up to AFTER_THE_LAST_REST states past its last rest)."""
    started = time.perf_counter()
    result = plan_task(task, planner)
    seconds = time.perf_counter() - started
    s = result["summary"]
    row = {"success": s["success"], "failure_reason": s["failure_reason"], "max_acc_deg": s["max_acc_deg"],
           "mean_acc_deg": s["mean_acc_deg"], "regrasps": s["counts"].get("regrasps", 0),
           "handovers": s["counts"].get("handovers", 0), "placements": len(result.get("placements", [])),
           "states": s["states"], "seconds": round(seconds, 3), "check_ok": None}
    if s["success"]:
        report = check_result(result)
        row["check_ok"], row["check_problems"] = report.ok, report.problems[:5]
        if sim and result.get("placements"):
            from tetherplan.sim import simulate
            from tetherplan.sim.placed import PLACED_DRIFT

            rests = [i for i, st in enumerate(result["states"]) if st.get("placement") is not None]
            if through_rests:
                result = dict(result, states=result["states"][:rests[-1] + 1 + AFTER_THE_LAST_REST])
            replay = simulate(result)
            drift = replay["totals"].get("max_placed_drift_m")
            reached = replay["totals"].get("states_simulated", 0) > rests[-1]
            row.update(sim_ok=replay["ok"], sim_fault=replay["fault"], max_placed_drift_m=drift,
                       sim_states=len(result["states"]), rests_replayed=reached,
                       placed_kept=bool(reached and drift is not None and drift <= PLACED_DRIFT))
    return row


def run(count, seed, planners, sim=False, budget=None, through_rests=False):
    rows = []
    tasks = regrasp_tasks(count, seed)
    for task, common in tqdm(tasks, desc=f"seed {seed}", unit=" task", leave=False):
        if budget is not None:
            data = task.to_dict()
            data["planner"] = {**data["planner"], "time_budget": budget}
            task = task_from_dict(data, name=task.name)
        for planner in planners:
            r = trial(task, planner, sim, through_rests)
            row = {"task": task.name, "seed": seed, "common_grasps": common, "planner": planner, **r}
            rows.append(row)
            print(f"{task.name:<14}{LABELS[planner]:<5}{'yes' if r['success'] else 'no':<5}"
                  f"{_fmt(r['max_acc_deg'])}{_fmt(r['mean_acc_deg'])}{r['regrasps']:>4}{r['handovers']:>4}"
                  f"{r['seconds']:>8.1f}"
                  f"{'' if r['check_ok'] is None else ('  ok' if r['check_ok'] else '  CHECK FAILS')}"
                  f"{'' if 'sim_ok' not in row else '  sim ' + ('ok' if row['sim_ok'] else 'FAULT') + _drift(row)}"
                  f"{'' if r['success'] else '  ' + str(r['failure_reason'])[:120]}", flush=True)
    return rows


def _fmt(value, width=9):
    return f"{value:>{width}.2f}" if value is not None else f"{'-':>{width}}"


def _drift(row):
    d = row.get("max_placed_drift_m")
    return "" if d is None else f" (placed tool moved {1000 * d:.1f} mm)"


def summary(rows, planners):
    out = {}
    for planner in planners:
        mine = [r for r in rows if r["planner"] == planner]
        ok = [r for r in mine if r["success"]]
        sims = [r for r in ok if "sim_ok" in r]
        drifts = [r["max_placed_drift_m"] for r in sims if r.get("max_placed_drift_m") is not None]
        out[planner] = {
            "tasks": len(mine), "planned": len(ok), "check_ok": sum(bool(r["check_ok"]) for r in ok),
            "within_30_deg": sum(r["max_acc_deg"] <= 30.0 for r in ok),
            "max_acc_deg_max": max((r["max_acc_deg"] for r in ok), default=None),
            "mean_acc_deg_mean": float(np.mean([r["mean_acc_deg"] for r in ok])) if ok else None,
            "regrasps": sum(r["regrasps"] for r in ok), "handovers": sum(r["handovers"] for r in ok),
            "seconds_median": float(np.median([r["seconds"] for r in mine])) if mine else None,
            "replayed": len(sims), "replays_ok": sum(bool(r["sim_ok"]) for r in sims),
            "placed_kept": sum(bool(r.get("placed_kept")) for r in sims),
            "max_placed_drift_m": max(drifts, default=None),
        }
    return out


def markdown(summ, planners) -> str:
    lines = ["| planner | planned | passes check | max A_cc <= 30 deg | max of max A_cc (deg) | mean A_cc (deg) | "
             "regrasps | handovers | median s | replays ok | placed tool kept within 5 mm | "
             "placed tool moved (max, mm) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for p in planners:
        e = summ[p]
        acc = "-" if e["max_acc_deg_max"] is None else f"{e['max_acc_deg_max']:.1f}"
        mean = "-" if e["mean_acc_deg_mean"] is None else f"{e['mean_acc_deg_mean']:.1f}"
        drift = "-" if e["max_placed_drift_m"] is None else f"{1000 * e['max_placed_drift_m']:.1f}"
        replays = f"{e['replays_ok']}/{e['replayed']}" if e["replayed"] else "-"
        kept = f"{e['placed_kept']}/{e['replayed']}" if e["replayed"] else "-"
        lines.append(f"| {LABELS[p]} | {e['planned']}/{e['tasks']} | {e['check_ok']} | {e['within_30_deg']} | {acc} | "
                     f"{mean} | {e['regrasps']} | {e['handovers']} | {e['seconds_median']:.1f} | {replays} | {kept} | "
                     f"{drift} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=10, help="tasks per seed where O without regrasps fails")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--planners", nargs="+", default=["omms", "omms+cmms", "handover"], choices=list(LABELS))
    parser.add_argument("--sim", action="store_true", help="replay every plan that puts the tool down (slow)")
    parser.add_argument("--sim-through-rests", action="store_true",
                        help="with --sim, replay each plan only until the tool is lifted off its last placement")
    parser.add_argument("--time-budget", type=float, default=None,
                        help="planner.time_budget (s) for every plan (default: the task default)")
    parser.add_argument("--out", default="out/bench")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    report = {"format": "tetherplan.regrasp_tasks/1", "count": args.count, "seeds": args.seeds, "cable": CABLE,
              "time_budget": args.time_budget,
              "by_seed": {}}
    text = []
    for seed in args.seeds:
        rows = run(args.count, seed, args.planners, sim=args.sim, budget=args.time_budget,
                   through_rests=args.sim_through_rests)
        summ = summary(rows, args.planners)
        report["by_seed"][str(seed)] = {"summary": summ, "rows": rows}
        text.append(f"### seed {seed}: {len(rows) // len(args.planners)} tasks O without regrasps fails\n\n"
                    + markdown(summ, args.planners))
    (out / "regrasp_tasks.json").write_text(json.dumps(report, indent=1))
    (out / "regrasp_tasks.md").write_text("\n".join(text))
    print("\n" + "\n".join(text))
    print(f"wrote {out / 'regrasp_tasks.json'}, {out / 'regrasp_tasks.md'}")


if __name__ == "__main__":
    main()
