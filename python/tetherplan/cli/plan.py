"""`tetherplan plan`: plan a task file with a named planner and write its result file."""

from __future__ import annotations

import sys

from ..io.result import write_result
from ..planners.registry import PLANNERS, plan_task


def run(args) -> int:
    result = plan_task(args.task, args.planner, quiet=args.quiet, allow_large=args.allow_large)

    path = write_result(result, args.output)
    s = result["summary"]
    if s["success"]:
        print(f"{args.planner}: {s['states']} states, max A_cc {s['max_acc_deg']:.2f} deg, "
              f"mean {s['mean_acc_deg']:.2f} deg -> {path}")
        return 0
    print(f"{args.planner}: no plan: {s['failure_reason']} -> {path}", file=sys.stderr)
    return 2


def add_parser(commands) -> None:
    plan = commands.add_parser("plan", help="plan a task file and write a result file",
                               description="Plan TASK with a planner; exit status 2 when no plan is found "
                                           "(the result file then says why).")
    plan.add_argument("task", help="task file (YAML)")
    plan.add_argument("--planner", choices=PLANNERS, default="omms")
    plan.add_argument("-o", "--output", required=True, help="result file to write (JSON)")
    plan.add_argument("--quiet", action="store_true", help="no progress display")
    plan.add_argument("--allow-large", action="store_true",
                      help="read task files over the size or obstacle limits (docs/task_format.md, \"Bounds\")")
    plan.set_defaults(run=run, output_files=lambda a: [(a.output, "-o")])
