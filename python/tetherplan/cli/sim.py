"""`tetherplan sim`: replay a result in PyBullet with a simulated cable."""

from __future__ import annotations

import sys
from pathlib import Path

from tqdm import tqdm

from ..errors import TaskError
from ..io.result import read_result, validate_result
from ..io.trajectory import read_trajectory
from ..sim import SimSettings, simulate_result


def run(args) -> int:
    result = read_result(args.result)
    summary = result.get("summary")
    if isinstance(summary, dict) and summary.get("success") is False:
        raise TaskError(f"{args.result}: a planning failure ({summary.get('failure_reason')}): nothing to replay")
    validate_result(result, args.result)
    settings = SimSettings(state_duration=args.state_duration, tension=args.tension)
    trajectory = read_trajectory(args.trajectory) if args.trajectory else None
    with tqdm(total=len(result["states"]), desc=f"sim {Path(args.result).name}", unit=" state",
              disable=args.quiet or None, leave=False) as bar:
        def progress(done, total):
            bar.update(done - bar.n)
        try:
            report = simulate_result(result, gif=args.gif, mp4=args.mp4, report=args.report, settings=settings,
                                     progress=progress, gui=args.gui, trajectory=trajectory)
        except ValueError as exc:
            raise TaskError(f"{args.result}: {exc}") from exc
    t = report["totals"]
    print(f"{args.result}: simulated {t['states_simulated']} of {t['states']} states "
          f"({t['simulated_seconds']:.1f} s simulated, {report['timing'].get('realtime_factor')} x real time)")
    if report["max_deviation_m"] is not None:
        held = t["max_deviation_while_held_m"]
        print(f"  largest deviation from the planned cable: {report['max_deviation_m']:.3f} m "
              f"(state {report['max_deviation_state']}); while the slider is held: "
              f"{'-' if held is None else f'{held:.3f} m'}")
    contacts = ", ".join(f"{name} ({n} states)" for name, n in t["contacts"].items()) or "none"
    print(f"  cable contacts: {contacts}")
    for key, path in (("report", args.report), ("GIF", args.gif), ("MP4", args.mp4)):
        if path:
            print(f"  {key}: {path}")
    if report["fault"]:
        print(f"{args.result}: simulation stopped: {report['fault']}", file=sys.stderr)
        return 3
    return 0


def add_parser(commands) -> None:
    sim = commands.add_parser(
        "sim", help="replay a result in PyBullet with a simulated cable",
        description="Replay RESULT in PyBullet (headless unless --gui): the arms under position control, "
                    "the cable a chain of capsules through the slider to the balancer (or its fixed end). "
                    "Reports per state the cable's contacts, its bending at T and its deviation from the "
                    "planned cable; renders a GIF/MP4. Exit status 3 when the simulation stops at a fault "
                    "(a state that jumps, an unstable or escaped cable).")
    sim.add_argument("result", help="result file (JSON)")
    sim.add_argument("--gif", help="write the animation as a GIF")
    sim.add_argument("--mp4", help="write the animation as an MP4 (needs imageio-ffmpeg)")
    sim.add_argument("--report", help="write the simulation report (JSON)")
    sim.add_argument("--gui", action="store_true", help="open PyBullet's window (needs a display)")
    sim.add_argument("--state-duration", type=float, default=0.05,
                     help="seconds per planned state (default 0.05: 0.02 rad steps at 0.4 rad/s)")
    sim.add_argument("--trajectory", help="replay on the clock of this timed trajectory (`tetherplan export "
                                          "RESULT`, JSON) instead of --state-duration per state")
    sim.add_argument("--tension", type=float, default=10.0, help="the balancer's pull, N (default 10)")
    sim.add_argument("--quiet", action="store_true", help="no progress display")
    sim.set_defaults(run=run, output_files=lambda a: [(a.gif, "--gif"), (a.mp4, "--mp4"), (a.report, "--report")])
