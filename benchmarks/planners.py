"""Planning time per stage and A_cc for the O+C ("omms+cmms"), OMMS ("O")
and handover ("H") planners on the paper's six benchmark tasks, beside the
paper's Table I figures; for O+C also the CMMS stages (slider-grasp
ranking, candidates, connect with its timed bridges) and the counts of IK
calls, collision checks and RRT / bridge queries. Prints a table and writes JSON; numbers are reported, never
asserted. Each result is also re-validated by the independent checker."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from tetherplan.verify.check import check_result
from tetherplan.paper import PAPER_TABLE_I, TASKS
from tetherplan.planners.registry import plan_task

STAGES = ("ik", "grasp_selection", "handover_search", "graph_search", "slider_grasp_ranking", "cmms_candidates",
          "cmms_connect", "rrt", "acc")
COUNTS = ("ik_calls", "collision_checks", "rrt_queries")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default=str(TASKS))
    parser.add_argument("--planners", nargs="+", default=["omms+cmms", "omms", "handover"])
    parser.add_argument("--out", default="out/bench")
    args = parser.parse_args(argv)
    rows = []
    for planner in args.planners:
        for number in range(1, 7):
            path = Path(args.tasks) / f"bench{number}.yaml"
            started = time.perf_counter()
            result = plan_task(path, planner)
            seconds = time.perf_counter() - started
            s = result["summary"]
            report = check_result(result) if s["success"] else None
            paper = PAPER_TABLE_I.get(planner, [(None, None)] * 6)[number - 1]
            rows.append(dict(bench=number, planner=planner, success=s["success"], failure_reason=s["failure_reason"],
                             max_acc_deg=s["max_acc_deg"], mean_acc_deg=s["mean_acc_deg"],
                             paper_max_acc_deg=paper[0], paper_mean_acc_deg=paper[1],
                             states=s["states"], seconds=seconds, stages=s["planning_time"], counts=s["counts"],
                             check_ok=None if report is None else report.ok))
    print(f"{'bench':<6}{'planner':<10}{'ok':<4}{'max A_cc':>9}{'mean':>7}{'paper max':>10}{'mean':>7}"
          f"{'states':>8}{'total s':>9}" + "".join(f"{k[:10]:>11}" for k in STAGES)
          + "".join(f"{k[:10]:>11}" for k in COUNTS) + f"{'check':>7}")
    for r in rows:
        fmt = lambda v, w, p=2: f"{v:>{w}.{p}f}" if v is not None else f"{'-':>{w}}"
        print(f"{r['bench']:<6}{r['planner']:<10}{('yes' if r['success'] else 'no'):<4}"
              f"{fmt(r['max_acc_deg'], 9)}{fmt(r['mean_acc_deg'], 7)}{fmt(r['paper_max_acc_deg'], 10)}"
              f"{fmt(r['paper_mean_acc_deg'], 7)}{r['states']:>8}{r['seconds']:>9.2f}"
              + "".join(fmt(r["stages"].get(k), 11, 3) for k in STAGES)
              + "".join(f"{r['counts'].get(k, 0):>11}" for k in COUNTS)
              + f"{('ok' if r['check_ok'] else ('-' if r['check_ok'] is None else 'FAIL')):>7}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "planners.json").write_text(json.dumps(rows, indent=2))
    print(f"\nwrote {out / 'planners.json'}")


if __name__ == "__main__":
    main()
