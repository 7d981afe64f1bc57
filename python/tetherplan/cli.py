"""The `tetherplan` command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import PlanningError, TaskError


def _demo(args) -> int:
    from .robot import Robot
    from .showcase import run_showcase

    robot = Robot.load(args.robot)
    run_showcase(robot, Path(args.out))
    print(f"results in {Path(args.out).resolve()}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tetherplan",
        description="Dual-arm manipulation planning for tethered tools.")
    commands = parser.add_subparsers(dest="command", required=True)
    demo = commands.add_parser(
        "demo", help="the main job on built-in defaults",
        description="Run the built-in demonstration on the default robot and write its "
                    "outputs to a folder. For now: IK for a set of tool-handling poses with "
                    "both arms, a summary table and a JSON record.")
    demo.add_argument("--robot", default="nextage",
                      help="built-in robot name or robot description YAML (default: nextage)")
    demo.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")
    demo.set_defaults(run=_demo)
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


if __name__ == "__main__":
    sys.exit(main())
