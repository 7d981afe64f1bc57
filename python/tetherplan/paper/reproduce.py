"""`tetherplan bench paper`: the paper's Table I (the six benchmarks with
O+C, O and H, max and mean A_cc, beside the paper's figures, with the
reductions) and Fig. 8 (A_cc against the state index), from one command
(Table II is table2.py). Every plan is seeded (the task's seed), so a rerun
gives the same numbers apart from the planning times."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..analysis.sweep import run_trials
from ..planners.registry import plan_task
from ..verify.check import check_result
from . import PAPER_TABLE_I, task_path

PLANNERS = ("omms+cmms", "omms", "handover")
LABELS = {"omms+cmms": "O+C", "omms": "O", "handover": "H"}
QUICK_BENCHMARKS = (4,)


def table1_trial(number: int, planner: str) -> tuple[dict, list[float]]:
    """One cell of Table I: the row (bench, planner, max/mean A_cc, success,
    planning time, check) and the A_cc curve (degrees)."""
    started = time.perf_counter()
    result = plan_task(task_path(number), planner, quiet=True)
    seconds = time.perf_counter() - started
    s = result["summary"]
    report = check_result(result) if s["success"] else None
    paper = PAPER_TABLE_I[planner][number - 1]
    row = {"bench": number, "planner": planner, "success": s["success"],
           "failure_reason": s["failure_reason"], "max_acc_deg": s["max_acc_deg"],
           "mean_acc_deg": s["mean_acc_deg"], "planning_time": round(seconds, 3),
           "check_ok": None if report is None else report.ok,
           "paper_max_acc_deg": paper[0], "paper_mean_acc_deg": paper[1]}
    return row, np.degrees([st["acc"] for st in result["states"]]).tolist()


def table1(benchmarks=range(1, 7), progress=None, ray: str | None = None) -> tuple[list[dict], dict]:
    """Rows and A_cc curves of every (benchmark, planner), in that order;
    as Ray tasks when `ray` is given (see analysis/sweep.py)."""
    cells = [(number, planner) for number in benchmarks for planner in PLANNERS]
    done = run_trials(table1_trial, cells, ray=ray, progress=progress)
    rows = [row for row, _ in done]
    curves = {cell: np.asarray(curve) for cell, (_, curve) in zip(cells, done)}
    return rows, curves


def reductions(rows) -> dict:
    """O+C's maximum A_cc against O's and H's, per benchmark and on average, ours and the paper's."""
    by = {(r["bench"], r["planner"]): r for r in rows}
    out = {}
    for other in ("omms", "handover"):
        ours, paper = [], []
        for number in sorted({r["bench"] for r in rows}):
            a, b = by.get((number, "omms+cmms")), by.get((number, other))
            if a and b and a["success"] and b["success"] and b["max_acc_deg"] > 0:
                ours.append(1 - a["max_acc_deg"] / b["max_acc_deg"])
            pa, pb = PAPER_TABLE_I["omms+cmms"][number - 1][0], PAPER_TABLE_I[other][number - 1][0]
            paper.append(1 - pa / pb)
        out[f"vs_{LABELS[other]}"] = {"ours_mean": float(np.mean(ours)) if ours else None,
                                      "ours_per_bench": ours, "paper_mean": float(np.mean(paper))}
    return out


def table1_markdown(rows, reduction) -> str:
    lines = ["| bench | planner | ours max / mean (deg) | paper max / mean | success | plan s | check |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        ours = (f"{r['max_acc_deg']:.2f} / {r['mean_acc_deg']:.2f}" if r["success"] else "no plan")
        lines.append(f"| {r['bench']} | {LABELS[r['planner']]} | {ours} | {r['paper_max_acc_deg']:.2f} / "
                     f"{r['paper_mean_acc_deg']:.2f} | {'yes' if r['success'] else 'no'} | {r['planning_time']:.1f} | "
                     f"{'ok' if r['check_ok'] else ('-' if r['check_ok'] is None else 'FAIL')} |")
    lines.append("")
    for key, value in reduction.items():
        ours = "-" if value["ours_mean"] is None else f"{100 * value['ours_mean']:.0f} %"
        lines.append(f"Reduction of the maximum A_cc, O+C {key.replace('_', ' ')}: ours {ours} on average "
                     f"(over the {len(value['ours_per_bench'])} benchmarks where both planned and the other's "
                     f"maximum is above 0), the paper {100 * value['paper_mean']:.0f} %.")
    return "\n".join(lines) + "\n"


def figure8(curves, path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    benchmarks = sorted({b for b, _ in curves})
    columns = min(3, len(benchmarks))
    rows = int(np.ceil(len(benchmarks) / columns))
    fig, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 3.0 * rows), squeeze=False)
    for ax, number in zip(axes.flat, benchmarks):
        for planner in PLANNERS:
            acc = curves.get((number, planner))
            if acc is not None and len(acc):
                ax.plot(np.arange(len(acc)), acc, label=LABELS[planner], linewidth=1)
        ax.set_title(f"benchmark {number}", fontsize=10)
        ax.set_xlabel("state index")
        ax.set_ylabel("A_cc (deg)")
        ax.legend(fontsize=8)
    for ax in list(axes.flat)[len(benchmarks):]:
        ax.set_visible(False)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def reproduce(out, quick: bool = False, progress=None, ray: str | None = None) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    benchmarks = QUICK_BENCHMARKS if quick else range(1, 7)
    rows, curves = table1(benchmarks, progress, ray=ray)
    reduction = reductions(rows)
    summary = {"format": "tetherplan.table1/1", "rows": rows, "reductions": reduction, "quick": quick}
    (out / "table1.json").write_text(json.dumps(summary, indent=1) + "\n")
    (out / "table1.md").write_text(table1_markdown(rows, reduction))
    figure8(curves, out / "fig8.png")
    return summary
