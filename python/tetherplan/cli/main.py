"""The `tetherplan` command line: one sub-command per module of this package.

Every command checks its output paths before it starts. Ctrl-C (SIGINT) and
SIGTERM end any command with one line on stderr and exit status 130 or 143
(128 + the signal's number), after removing the files it had created or
changed so far: what is left is complete."""

from __future__ import annotations

import argparse
import importlib
import signal
import sys

from ..errors import PlanningError, TaskError
from ..interrupts import signals_held
from .outputs import Outputs, check_output_file, check_output_folder

COMMANDS = ("demo", "plan", "check", "sim", "export", "view", "workspace", "bench", "grasps")


class Terminated(BaseException):
    """Raised in the main thread when SIGTERM arrives."""


def _on_sigterm(signum, frame):
    raise Terminated()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tetherplan",
        description="Dual-arm manipulation planning for tethered tools.")
    commands = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        importlib.import_module(f"{__package__}.{name}").add_parser(commands)
    return parser


def _outputs(args) -> Outputs:
    """Check the command's output paths (before any work) and track them."""
    paths = []
    for path, option in getattr(args, "output_files", lambda a: [])(args):
        if path is not None:
            paths.append(check_output_file(path, option))
    for path, option in getattr(args, "output_folders", lambda a: [])(args):
        if path is not None:
            paths.append(check_output_folder(path, option))
    return Outputs(paths)


def _stopped(outputs, message: str) -> None:
    for sig in (signal.SIGINT, signal.SIGTERM):   # a second signal does not cut the clean-up short
        try:
            signal.signal(sig, signal.SIG_IGN)
        except ValueError:
            pass
    removed = outputs.discard() if outputs is not None else []
    note = f" (removed {len(removed)} partial output file{'s' if len(removed) != 1 else ''})" if removed else ""
    print(f"\ntetherplan: {message}{note}", file=sys.stderr)


def main(argv=None) -> int:
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: signals stay as they are
        previous = None
    outputs = None
    try:
        # Importing the commands takes most of a short command's first second.
        with signals_held():
            parser = build_parser()
        args = parser.parse_args(argv)
        outputs = _outputs(args)
        args.outputs = outputs
        return args.run(args)
    except KeyboardInterrupt:
        _stopped(outputs, "interrupted")
        return 128 + int(signal.SIGINT)
    except Terminated:
        _stopped(outputs, "terminated")
        return 128 + int(signal.SIGTERM)
    except TaskError as exc:
        print(f"tetherplan: error: {exc}", file=sys.stderr)
        return 1
    except PlanningError as exc:
        print(f"tetherplan: planning failed: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"tetherplan: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
