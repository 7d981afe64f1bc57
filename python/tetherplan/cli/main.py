"""The `tetherplan` command line: one sub-command per module of this package."""

from __future__ import annotations

import argparse
import sys

from ..errors import PlanningError, TaskError
from . import bench, check, demo, export, grasps, plan, sim, view, workspace

COMMANDS = (demo, plan, check, sim, export, view, workspace, bench, grasps)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tetherplan",
        description="Dual-arm manipulation planning for tethered tools.")
    commands = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(commands)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except TaskError as exc:
        print(f"tetherplan: error: {exc}", file=sys.stderr)
        return 1
    except PlanningError as exc:
        print(f"tetherplan: planning failed: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"tetherplan: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 1
