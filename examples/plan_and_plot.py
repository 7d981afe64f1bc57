"""Plan one of the paper's benchmark tasks with O+C and with O, check both
results, and plot their angle accumulation A_cc against the state index.

    python examples/plan_and_plot.py [--bench 4] [--out out/examples]
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import tetherplan as tp
from tetherplan.paper import task_path


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bench", type=int, default=4, choices=range(1, 7), help="paper benchmark (1-6)")
    parser.add_argument("--out", type=Path, default=Path("out/examples"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    task = tp.load_task(task_path(args.bench))
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for planner in ("omms+cmms", "omms"):
        result = tp.plan_task(task, planner)
        summary = result["summary"]
        if not summary["success"]:
            raise SystemExit(f"{planner}: no plan: {summary['failure_reason']}")
        report = tp.check_result(result)
        if not report.ok:
            raise SystemExit(f"{planner}: the checker found problems: {report.problems[:3]}")
        tp.write_result(result, args.out / f"bench{args.bench}-{planner}.json")
        acc = np.degrees([state["acc"] for state in result["states"]])
        ax.plot(acc, label=f"{planner} (max {summary['max_acc_deg']:.1f} deg)")
        print(f"{planner:10s} states {len(acc):5d}  max A_cc {summary['max_acc_deg']:6.2f} deg  "
              f"mean {summary['mean_acc_deg']:5.2f} deg  check ok")
    ax.axhline(task.planner["threshold_deg"], color="grey", linestyle=":", label="threshold")
    ax.set_xlabel("state index")
    ax.set_ylabel("A_cc (deg)")
    ax.set_title(f"paper benchmark {args.bench}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / f"bench{args.bench}-acc.png", dpi=100)
    print(f"wrote {args.out / f'bench{args.bench}-acc.png'}")


if __name__ == "__main__":
    main()
