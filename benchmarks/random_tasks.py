"""The planners on seeded random 3-goal tasks (tetherplan.analysis.random_tasks):
tool orientations uniform over all rotations, centres in the dual-arm region,
the tail above the table and below the balancer, at least 15 grasps common to
the start and every goal. For each task and planner: success, the failure
reason, max and mean A_cc, planning time and the independent checker's
verdict. Prints a table and writes JSON (random_tasks.json) and Markdown;
numbers are reported, never asserted."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from tetherplan.analysis.random_tasks import random_tasks
from tetherplan.planners.registry import plan_task
from tetherplan.verify.check import check_result

LABELS = {"omms": "O", "omms+cmms": "O+C", "handover": "H"}


def run(count: int, seed: int, planners: list[str]) -> list[dict]:
    rows = []
    for task, common in random_tasks(count, seed=seed):
        for planner in planners:
            started = time.perf_counter()
            result = plan_task(task, planner)
            seconds = time.perf_counter() - started
            s = result["summary"]
            report = check_result(result) if s["success"] else None
            rows.append({"task": task.name, "seed": seed, "common_grasps": common, "planner": planner,
                         "success": s["success"], "failure_reason": s["failure_reason"],
                         "max_acc_deg": s["max_acc_deg"], "mean_acc_deg": s["mean_acc_deg"],
                         "max_acc_deg_before_release": s.get("max_acc_deg_before_release"),
                         "states": s["states"], "seconds": round(seconds, 3),
                         "check_ok": None if report is None else report.ok,
                         "check_problems": None if report is None else report.problems[:5]})
            print(f"{task.name:<14}{LABELS[planner]:<5}{'yes' if s['success'] else 'no':<5}"
                  f"{_fmt(s['max_acc_deg'])}{_fmt(s['mean_acc_deg'])}{seconds:>9.1f}"
                  f"{'' if report is None else ('  ok' if report.ok else '  CHECK FAILS')}"
                  f"{'' if s['success'] else '  ' + str(s['failure_reason'])[:150]}", flush=True)
    return rows


def _fmt(value, width=9):
    return f"{value:>{width}.2f}" if value is not None else f"{'-':>{width}}"


def summary(rows: list[dict], planners: list[str]) -> dict:
    out = {}
    by_task = {}
    for r in rows:
        by_task.setdefault(r["task"], {})[r["planner"]] = r
    for planner in planners:
        mine = [r for r in rows if r["planner"] == planner]
        planned = [r for r in mine if r["success"]]
        out[planner] = {
            "tasks": len(mine), "planned": len(planned),
            "check_ok": sum(bool(r["check_ok"]) for r in planned),
            "within_30_deg": sum(r["max_acc_deg"] <= 30.0 for r in planned),
            "max_acc_deg_median": float(np.median([r["max_acc_deg"] for r in planned])) if planned else None,
            "seconds_median": float(np.median([r["seconds"] for r in mine])) if mine else None,
            "seconds_max": float(max(r["seconds"] for r in mine)) if mine else None,
        }
    if "omms" in planners and "omms+cmms" in planners:
        o_only = [t for t, p in by_task.items() if p["omms"]["success"] and not p["omms+cmms"]["success"]]
        out["omms+cmms"]["tasks_o_plans_but_not_oc"] = o_only
    return out


def markdown(summ: dict, planners: list[str]) -> str:
    lines = ["| planner | planned | passes check | max A_cc <= 30 deg | median max A_cc (deg) | median s | max s |",
             "|---|---|---|---|---|---|---|"]
    for p in planners:
        e = summ[p]
        acc = "-" if e["max_acc_deg_median"] is None else f"{e['max_acc_deg_median']:.1f}"
        lines.append(f"| {LABELS[p]} | {e['planned']}/{e['tasks']} | {e['check_ok']} | {e['within_30_deg']} | "
                     f"{acc} | {e['seconds_median']:.1f} | {e['seconds_max']:.1f} |")
    if "tasks_o_plans_but_not_oc" in summ.get("omms+cmms", {}):
        lines.append("")
        lines.append("Tasks O plans and O+C does not: " + (", ".join(summ["omms+cmms"]["tasks_o_plans_but_not_oc"])
                                                           or "none"))
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=30, help="tasks per seed (default 30)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0], help="task seeds (default 0)")
    parser.add_argument("--planners", nargs="+", default=["omms", "omms+cmms", "handover"],
                        choices=list(LABELS))
    parser.add_argument("--out", default="out/bench")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    report = {"format": "tetherplan.random_tasks/1", "count": args.count, "seeds": args.seeds, "by_seed": {}}
    text = []
    for seed in args.seeds:
        rows = run(args.count, seed, args.planners)
        summ = summary(rows, args.planners)
        report["by_seed"][str(seed)] = {"summary": summ, "rows": rows}
        text.append(f"### seed {seed}, {args.count} tasks\n\n" + markdown(summ, args.planners))
    (out / "random_tasks.json").write_text(json.dumps(report, indent=1))
    (out / "random_tasks.md").write_text("\n".join(text))
    print("\n" + "\n".join(text))
    print(f"wrote {out / 'random_tasks.json'}, {out / 'random_tasks.md'}")


if __name__ == "__main__":
    main()
