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
from pathlib import Path

import numpy as np

from tqdm import tqdm

from tetherplan.analysis.random_tasks import plan_and_check, random_tasks
from tetherplan.analysis.sweep import LOCAL, run_trials

LABELS = {"omms": "O", "omms+cmms": "O+C", "handover": "H"}


def run(count: int, seed: int, planners: list[str], ray: str | None = None, replay=()) -> list[dict]:
    """Every (task, planner) of the seed, serially or as Ray tasks (`ray`:
    "local" or a cluster's address); rows in that order either way. The
    plans of the planners in `replay` are also replayed in PyBullet."""
    tasks = random_tasks(count, seed=seed)
    cells = [(task, common, planner) for task, common in tasks for planner in planners]
    with tqdm(total=len(cells), desc=f"seed {seed}", unit=" plan", leave=False) as bar:
        done = run_trials(plan_and_check, [(t.to_dict(), t.name, p, p in replay) for t, _, p in cells], ray=ray,
                          progress=bar.update)
    rows = []
    for (task, common, planner), r in zip(cells, done):
        rows.append({"task": task.name, "seed": seed, "common_grasps": common, "planner": planner, **r})
        print(f"{task.name:<14}{LABELS[planner]:<5}{'yes' if r['success'] else 'no':<5}"
              f"{_fmt(r['max_acc_deg'])}{_fmt(r['mean_acc_deg'])}{r['seconds']:>9.1f}"
              f"{'' if r['check_ok'] is None else ('  ok' if r['check_ok'] else '  CHECK FAILS')}"
              f"{_replay_text(r.get('replay'))}"
              f"{'' if r['success'] else '  ' + str(r['failure_reason'])[:150]}", flush=True)
    return rows


def _replay_text(replay) -> str:
    if not replay:
        return ""
    return (f"  replay {'whole' if replay['replayed_whole'] else 'CUT: ' + str(replay['fault'])}, "
            f"{100 * replay['cable_contact_share']:.1f} % cable-robot contact, "
            f"held within {replay['max_deviation_held_m'] or 0.0:.3f} m")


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
            "model_cable_contact_free": sum(r.get("model_cable_contact_states") == 0 for r in planned),
            # A stage a plan never entered counts as 0 s for it.
            "stage_seconds_median": {k: float(np.median([r.get("stages", {}).get(k, 0.0) for r in mine]))
                                     for k in sorted({k for r in mine for k in r.get("stages", {})})},
        }
        replays = [r["replay"] for r in planned if r.get("replay")]
        if replays:
            out[planner]["replays"] = {
                "replayed": len(replays), "whole": sum(r["replayed_whole"] for r in replays),
                "contact_share_max": max(r["cable_contact_share"] for r in replays),
                "within_2_percent": sum(r["cable_contact_share"] <= 0.02 for r in replays),
                "held_deviation_max_m": max((r["max_deviation_held_m"] for r in replays
                                             if r["max_deviation_held_m"] is not None), default=None)}
    if "omms" in planners and "omms+cmms" in planners:
        o_only = [t for t, p in by_task.items() if p["omms"]["success"] and not p["omms+cmms"]["success"]]
        out["omms+cmms"]["tasks_o_plans_but_not_oc"] = o_only
        if out["omms"]["seconds_median"]:
            out["omms+cmms"]["seconds_median_over_o"] = out["omms+cmms"]["seconds_median"] / out["omms"]["seconds_median"]
    return out


def markdown(summ: dict, planners: list[str]) -> str:
    lines = ["| planner | planned | passes check | max A_cc <= 30 deg | median max A_cc (deg) | median s | max s |",
             "|---|---|---|---|---|---|---|"]
    for p in planners:
        e = summ[p]
        acc = "-" if e["max_acc_deg_median"] is None else f"{e['max_acc_deg_median']:.1f}"
        lines.append(f"| {LABELS[p]} | {e['planned']}/{e['tasks']} | {e['check_ok']} | {e['within_30_deg']} | "
                     f"{acc} | {e['seconds_median']:.1f} | {e['seconds_max']:.1f} |")
    for p in planners:
        e = summ[p]
        line = f"{LABELS[p]}: the modelled cable touches the robot in no state in {e['model_cable_contact_free']} plans"
        if "replays" in e:
            r = e["replays"]
            line += (f"; replays: {r['whole']}/{r['replayed']} whole, {r['within_2_percent']} with cable-robot "
                     f"contact in at most 2 % of states (largest {100 * r['contact_share_max']:.1f} %)")
            if r["held_deviation_max_m"] is not None:
                line += f", held cable within {r['held_deviation_max_m']:.3f} m of the plan"
        lines += ["", line]
    lines.append("")
    lines.append("Median seconds per stage: " + "; ".join(
        f"{LABELS[p]}: " + ", ".join(f"{k} {v:.2f}" for k, v in summ[p]["stage_seconds_median"].items() if v >= 0.005)
        for p in planners))
    if "seconds_median_over_o" in summ.get("omms+cmms", {}):
        lines.append("")
        lines.append(f"O+C's median time over O's: {summ['omms+cmms']['seconds_median_over_o']:.1f}x")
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
    parser.add_argument("--ray", nargs="?", const=LOCAL, default=None, metavar="ADDRESS",
                        help="plan as Ray tasks: on a local Ray, or on the cluster at ADDRESS (the [cluster] extra)")
    parser.add_argument("--replay", nargs="+", default=[], choices=list(LABELS), metavar="PLANNER",
                        help="replay these planners' plans in PyBullet: cable-robot contact share and deviation "
                             "(slow; e.g. --replay omms+cmms)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    report = {"format": "tetherplan.random_tasks/1", "count": args.count, "seeds": args.seeds, "replay": args.replay,
              "by_seed": {}}
    text = []
    for seed in args.seeds:
        rows = run(args.count, seed, args.planners, ray=args.ray, replay=args.replay)
        summ = summary(rows, args.planners)
        report["by_seed"][str(seed)] = {"summary": summ, "rows": rows}
        text.append(f"### seed {seed}, {args.count} tasks\n\n" + markdown(summ, args.planners))
    (out / "random_tasks.json").write_text(json.dumps(report, indent=1))
    (out / "random_tasks.md").write_text("\n".join(text))
    print("\n" + "\n".join(text))
    print(f"wrote {out / 'random_tasks.json'}, {out / 'random_tasks.md'}")


if __name__ == "__main__":
    main()
