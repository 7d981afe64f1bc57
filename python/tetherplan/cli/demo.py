"""`tetherplan demo`, the main job on built-in defaults: the paper's
benchmark 1 planned with O+C, O and H, each result re-checked, a short
table, the results, an A_cc plot in the style of the paper's Fig. 8 and an
animation of the O+C plan replayed with a simulated cable, in one folder."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..errors import TaskError
from ..io.result import write_result
from ..model.robot import Robot
from ..paper import task_path
from ..paper.reproduce import figure8
from ..planners.registry import plan_task
from ..sim import simulate_result
from ..verify.check import check_result

PLANNERS = ("omms+cmms", "omms", "handover")
LABELS = {"omms+cmms": "O+C", "omms": "O", "handover": "H"}


def run_demo(out, robot: str = "nextage", quick: bool = False, say=print, quiet: bool = False) -> Path:
    """`quick`: benchmark 4 and the first 150 states of its replay (for the
    tests). Progress bars on a terminal unless `quiet`."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if Robot.load(robot).name != "nextage":
        raise TaskError(f"demo: the paper's benchmarks are defined for NEXTAGE; --robot {robot!r} has none")
    bench = 4 if quick else 1
    say(f"planning the paper's benchmark {bench} with {', '.join(LABELS[p] for p in PLANNERS)} ...")
    results, curves, lines = {}, {}, []
    for planner in tqdm(PLANNERS, desc="demo: planning", unit=" planner", disable=quiet or None, leave=False):
        started = time.perf_counter()
        result = plan_task(task_path(bench), planner, quiet=True)
        seconds = time.perf_counter() - started
        path = write_result(result, out / f"bench{bench}-{planner}.json")
        s = result["summary"]
        check = check_result(result)
        results[planner] = result
        curves[(bench, planner)] = np.degrees([st["acc"] for st in result["states"]])
        if s["success"]:
            lines.append(f"{LABELS[planner]:<5}{'yes':<9}{s['max_acc_deg']:>10.2f}{s['mean_acc_deg']:>10.2f}"
                         f"{seconds:>10.1f}  {'ok' if check.ok else 'FAIL'}  {path.name}")
        else:
            lines.append(f"{LABELS[planner]:<5}{'no':<9}{'-':>10}{'-':>10}{seconds:>10.1f}  -     "
                         f"{s['failure_reason'][:60]}")
    say(f"{'':<5}{'success':<9}{'max A_cc':>10}{'mean':>10}{'plan s':>10}  check")
    for line in lines:
        say(line)
    figure8(curves, out / f"bench{bench}-acc.png")
    oc = results["omms+cmms"]
    if oc["summary"]["success"]:
        if quick:
            oc = dict(oc, states=oc["states"][:150])
        say("replaying the O+C plan with a simulated cable ...")
        with tqdm(total=len(oc["states"]), desc="demo: replay", unit=" state", disable=quiet or None,
                  leave=False) as bar:
            report = simulate_result(oc, gif=out / f"bench{bench}-omms+cmms.gif",
                                     report=out / f"bench{bench}-omms+cmms-sim.json",
                                     progress=lambda done, total: bar.update(done - bar.n))
        t = report["totals"]
        held = t.get("max_deviation_while_held_m")
        say(f"  {t['states_simulated']} of {t['states']} states replayed"
            + (f"; the simulated cable within {held:.3f} m of the planned one while the slider is held"
               if held is not None else "")
            + (f"; stopped: {report['fault']}" if report["fault"] else ""))
    say(f"results in {out.resolve()}")
    return out


def run(args) -> int:
    run_demo(Path(args.out), robot=args.robot, quick=args.quick, quiet=args.quiet)
    return 0


def add_parser(commands) -> None:
    demo = commands.add_parser(
        "demo", help="the main job on built-in defaults",
        description="Plan the paper's benchmark 1 with O+C, O and H, check each result, print a short table "
                    "and write the results, an A_cc plot and a GIF of the O+C plan replayed with a simulated "
                    "cable to a folder.")
    demo.add_argument("--robot", default="nextage", help="robot (the paper's benchmarks are NEXTAGE's)")
    demo.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")
    demo.add_argument("--quick", action="store_true", help="benchmark 4 and a short replay (for the tests)")
    demo.add_argument("--quiet", action="store_true", help="no progress display")
    demo.set_defaults(run=run, output_folders=lambda a: [(a.out, "--out")])
