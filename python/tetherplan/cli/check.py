"""`tetherplan check`: re-validate a result file independently."""

from __future__ import annotations

import sys

from ..io.result import read_result, validate_result
from ..verify.check import check_result


def run(args) -> int:
    result = read_result(args.result)
    validate_result(result, args.result)
    report = check_result(result, collisions=not args.no_collisions)
    for problem in report.problems:
        print(f"{args.result}: {problem}")
    if report.ok:
        checked = ", ".join(f"{k} {v}" for k, v in report.checked.items())
        status = "success" if result["summary"]["success"] else "a reported failure"
        print(f"{args.result}: ok ({status}; checked {checked})")
        return 0
    print(f"{args.result}: {len(report.problems)} problem(s)", file=sys.stderr)
    return 1


def add_parser(commands) -> None:
    check = commands.add_parser("check", help="re-validate a result file independently",
                                description="Check limits, continuity, tool poses, cable endpoints, collisions "
                                            "(PyBullet) and A_cc (NumPy) of a result file; exit status 1 when "
                                            "anything is wrong.")
    check.add_argument("result", help="result file (JSON)")
    check.add_argument("--no-collisions", action="store_true", help="skip the PyBullet collision pass")
    check.set_defaults(run=run)
