"""The `tetherplan` command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..analysis.workspace import Box, analyse, jobs, write_outputs
from ..errors import PlanningError, TaskError
from ..grasps.database import grasp_database
from ..io.result import read_result, write_result
from ..model.robot import Robot
from ..paper import table2
from ..paper.reproduce import QUICK_BENCHMARKS, reproduce
from ..planners.registry import plan_task
from ..sim import SimSettings, simulate_result
from ..verify.check import check_result
from ..world.objects import load_object, load_tool
from .demo import run_demo

PLANNERS = ("omms", "handover", "omms+cmms")


def _demo(args) -> int:
    run_demo(Path(args.out), robot=args.robot, quick=args.quick)
    return 0


def _plan(args) -> int:
    result = plan_task(args.task, args.planner, quiet=args.quiet)

    path = write_result(result, args.output)
    s = result["summary"]
    if s["success"]:
        print(f"{args.planner}: {s['states']} states, max A_cc {s['max_acc_deg']:.2f} deg, "
              f"mean {s['mean_acc_deg']:.2f} deg -> {path}")
        return 0
    print(f"{args.planner}: no plan: {s['failure_reason']} -> {path}", file=sys.stderr)
    return 2


def _check(args) -> int:
    result = read_result(args.result)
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


def _sim(args) -> int:
    from tqdm import tqdm


    result = read_result(args.result)
    if not result["summary"]["success"]:
        raise TaskError(f"{args.result}: a planning failure ({result['summary']['failure_reason']}): nothing to replay")
    settings = SimSettings(state_duration=args.state_duration, tension=args.tension)
    with tqdm(total=len(result["states"]), desc=f"sim {Path(args.result).name}", unit=" state",
              disable=args.quiet or None, leave=False) as bar:
        def progress(done, total):
            bar.update(done - bar.n)
        try:
            report = simulate_result(result, gif=args.gif, mp4=args.mp4, report=args.report, settings=settings,
                                     progress=progress, gui=args.gui)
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


def _workspace(args) -> int:
    from tqdm import tqdm


    robot = Robot.load(args.robot)
    box = Box(step=0.1 if args.quick else 0.05)
    with tqdm(total=jobs(robot, box), desc="workspace", unit=" batch", disable=args.quiet or None,
              leave=False) as bar:
        analysis = analyse(robot, box, progress=bar.update)
    out = write_outputs(analysis, args.out)
    print(f"{robot.name}: {analysis['omega_cells']} cells reached by both arms (grid {box.step} m); best (x, y) "
          f"{tuple(analysis['best_xy'])} with {analysis['best_count']} z cells")
    print(f"  at the reference {tuple(analysis['reference'])}: M_p {analysis['M_p']:.4f}, G_p {analysis['G_p']} of "
          f"{analysis['slider_grasps']} slider grasps; M >= 0.8 M_p and G >= 0.5 G_p within "
          f"{analysis['sphere_radius']:.2f} m")
    print(f"  -> {out / 'workspace.json'}, columns.png, manipulability_slice.png, grasps_slice.png")
    return 0


def _bench(args) -> int:
    from tqdm import tqdm


    out, ok, written = Path(args.out), True, []
    if 1 in args.tables:
        count = (len(QUICK_BENCHMARKS) if args.quick else 6) * len(PLANNERS)
        with tqdm(total=count, desc="Table I", unit=" plan", disable=args.quiet or None, leave=False) as bar:
            summary = reproduce(out, quick=args.quick, progress=bar.update)
        print((out / "table1.md").read_text(), end="")
        ok &= all(r["check_ok"] is not False for r in summary["rows"])
        written += ["table1.json", "table1.md", "fig8.png"]
    if 2 in args.tables:
        count = table2.QUICK_TRIALS if args.quick else table2.TRIALS
        with tqdm(total=count, desc="Table II", unit=" trial", disable=args.quiet or None, leave=False) as bar:
            summary = table2.reproduce_table2(out, quick=args.quick, progress=bar.update)
        print((out / "table2.md").read_text(), end="")
        ok &= all(r.get("check_ok") is not False for r in summary["trials"])
        written += ["table2.json", "table2.md", "table2/"]
    print("-> " + ", ".join(str(out / name) for name in written))
    return 0 if ok else 1


def _grasps(args) -> int:
    robot = Robot.load(args.robot)
    try:
        obj = load_tool(args.tool)
    except TaskError:
        obj = load_object(args.tool)
    grasps = grasp_database(obj, robot, args.arm)
    summary = grasps.summary()
    print(f"{obj.name} with the {args.arm} gripper of {robot.name}: {summary['count']} grasps")
    for key, value in summary.items():
        if key != "count":
            print(f"  {key}: {value}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tetherplan",
        description="Dual-arm manipulation planning for tethered tools.")
    commands = parser.add_subparsers(dest="command", required=True)

    demo = commands.add_parser(
        "demo", help="the main job on built-in defaults",
        description="Plan the paper's benchmark 1 with O+C, O and H, check each result, print a short table "
                    "and write the results, an A_cc plot and a GIF of the O+C plan replayed with a simulated "
                    "cable to a folder.")
    demo.add_argument("--robot", default="nextage", help="robot (the paper's benchmarks are NEXTAGE's)")
    demo.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")
    demo.add_argument("--quick", action="store_true", help="benchmark 4 and a short replay (for the tests)")
    demo.set_defaults(run=_demo)

    plan = commands.add_parser("plan", help="plan a task file and write a result file",
                               description="Plan TASK with a planner; exit status 2 when no plan is found "
                                           "(the result file then says why).")
    plan.add_argument("task", help="task file (YAML)")
    plan.add_argument("--planner", choices=PLANNERS, default="omms")
    plan.add_argument("-o", "--output", required=True, help="result file to write (JSON)")
    plan.add_argument("--quiet", action="store_true", help="no progress display")
    plan.set_defaults(run=_plan)

    check = commands.add_parser("check", help="re-validate a result file independently",
                                description="Check limits, continuity, tool poses, cable endpoints, collisions "
                                            "(PyBullet) and A_cc (NumPy) of a result file; exit status 1 when "
                                            "anything is wrong.")
    check.add_argument("result", help="result file (JSON)")
    check.add_argument("--no-collisions", action="store_true", help="skip the PyBullet collision pass")
    check.set_defaults(run=_check)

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
    sim.add_argument("--tension", type=float, default=10.0, help="the balancer's pull, N (default 10)")
    sim.add_argument("--quiet", action="store_true", help="no progress display")
    sim.set_defaults(run=_sim)

    workspace = commands.add_parser(
        "workspace", help="reachability and slider manipulability around the balancer (SPEC 8)",
        description="Reachability of both arms on a 0.05 m grid (any of six hand orientations), the (x, y) "
                    "columns ranked by the z cells both arms reach, and the expected manipulability M and "
                    "feasible slider grasps G around the reference point (0.40, 0, 1.45), with the radius "
                    "within which M >= 0.8 M_p and G >= 0.5 G_p. Writes workspace.json and three heat maps.")
    workspace.add_argument("--robot", default="nextage", help="built-in robot name or robot description YAML")
    workspace.add_argument("--out", default="out/workspace", help="output folder (default: out/workspace)")
    workspace.add_argument("--quick", action="store_true", help="a 0.1 m grid (a quick look, and the tests)")
    workspace.add_argument("--quiet", action="store_true", help="no progress display")
    workspace.set_defaults(run=_workspace)

    bench = commands.add_parser("bench", help="reproduce the paper's experiments",
                                description="`bench paper`: Table I (six benchmarks x O+C, O, H; max and mean A_cc "
                                            "beside the paper's, reductions) and Fig. 8, and Table II (ten "
                                            "balancer-less trials with a box at a seeded random place, O and O+C, "
                                            "judged by the planner's cable model and in the simulation) into a "
                                            "folder. Exit status 1 if a result fails the checker.")
    bench.add_argument("suite", choices=["paper"])
    bench.add_argument("--out", default="out/paper", help="output folder (default: out/paper)")
    bench.add_argument("--tables", type=int, nargs="+", choices=[1, 2], default=[1, 2],
                       help="which tables (default: 1 2; Table I about 3 minutes, Table II about 35)")
    bench.add_argument("--quick", action="store_true", help="Table I on benchmark 4, Table II one trial (for the tests)")
    bench.add_argument("--quiet", action="store_true", help="no progress display")
    bench.set_defaults(run=_bench)

    grasps = commands.add_parser("grasps", help="build (or read from the cache) a grasp database",
                                 description="Report the count and spread of an object's grasps.")
    grasps.add_argument("tool", nargs="?", default="screwdriver", help="tool or object name or YAML path")
    grasps.add_argument("--robot", default="nextage")
    grasps.add_argument("--arm", default="right")
    grasps.set_defaults(run=_grasps)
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

