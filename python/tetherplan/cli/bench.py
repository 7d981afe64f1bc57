"""`tetherplan bench paper`: the paper's Tables I and II and Fig. 8;
`tetherplan bench sim`: the benchmarks' plans replayed with the simulated
cable."""

from __future__ import annotations

from pathlib import Path

from tqdm import tqdm

from ..analysis.sweep import LOCAL
from ..paper import replays, table2
from ..paper.reproduce import PLANNERS, QUICK_BENCHMARKS, reproduce
from .outputs import MANIFEST, Outputs, clear_previous, write_manifest


def run(args) -> int:
    out = Path(_out(args))
    # The files of the previous run into this folder go first, so that old
    # and new results never mix; this run's are listed in its manifest.
    clear_previous(out)
    outputs = getattr(args, "outputs", None) or Outputs([out])
    return (run_sim if args.suite == "sim" else run_paper)(args, out, outputs)


def run_sim(args, out, outputs) -> int:
    count = (len(replays.QUICK_BENCHMARKS) if args.quick else len(replays.BENCHMARKS)) * len(replays.PLANNERS)
    with tqdm(total=count, desc="bench sim", unit=" replay", disable=args.quiet or None, leave=False) as bar:
        table = replays.reproduce_sim(out, quick=args.quick, progress=bar.update, ray=args.ray)
    print((out / "sim.md").read_text(), end="")
    write_manifest(out, outputs, "bench sim" + (" --quick" if args.quick else ""))
    print("-> " + ", ".join(str(out / name) for name in ("sim.json", "sim.md", MANIFEST)))
    # A plan that was made but could not be replayed to its end is a failure of the command.
    return 0 if all(r["replayed_whole"] or not r["planned"] or args.quick for r in table["rows"]) else 1


def run_paper(args, out, outputs) -> int:
    ok, written = True, []
    if 1 in args.tables:
        count = (len(QUICK_BENCHMARKS) if args.quick else 6) * len(PLANNERS)
        with tqdm(total=count, desc="Table I", unit=" plan", disable=args.quiet or None, leave=False) as bar:
            summary = reproduce(out, quick=args.quick, progress=bar.update, ray=args.ray)
        print((out / "table1.md").read_text(), end="")
        ok &= all(r["check_ok"] is not False for r in summary["rows"])
        written += ["table1.json", "table1.md", "fig8.png"]
    if 2 in args.tables:
        count = table2.QUICK_TRIALS if args.quick else table2.TRIALS
        with tqdm(total=count, desc="Table II", unit=" trial", disable=args.quiet or None, leave=False) as bar:
            summary = table2.reproduce_table2(out, quick=args.quick, progress=bar.update, ray=args.ray)
        print((out / "table2.md").read_text(), end="")
        ok &= all(r.get("check_ok") is not False for r in summary["trials"])
        written += ["table2.json", "table2.md", "table2/"]
    write_manifest(out, outputs, "bench paper" + (" --quick" if args.quick else "")
                   + f" --tables {' '.join(map(str, args.tables))}")
    print("-> " + ", ".join(str(out / name) for name in written + [MANIFEST]))
    return 0 if ok else 1


def add_ray_argument(parser, what: str) -> None:
    parser.add_argument("--ray", nargs="?", const=LOCAL, default=None, metavar="ADDRESS",
                        help=f"run {what} as Ray tasks: on a local Ray started for the run, or on the cluster at "
                             "ADDRESS (e.g. ray://head:10001, or auto); needs the [cluster] extra. The numbers "
                             "are those of a run without --ray")


def add_parser(commands) -> None:
    bench = commands.add_parser("bench", help="reproduce the paper's experiments",
                                description="`bench paper`: Table I (six benchmarks x O+C, O, H; max and mean A_cc "
                                            "beside the paper's, reductions) and Fig. 8, and Table II (ten "
                                            "balancer-less trials, each with a box drawn where O's simulated "
                                            "cable sweeps the table, O and O+C, judged by the planner's cable "
                                            "model and in the simulation) into a folder. Exit status 1 if a "
                                            "result fails the checker. `bench sim`: "
                                            "the six benchmarks' O+C and O plans replayed whole in PyBullet "
                                            "(sim.json, sim.md: replayed to the end, the cable's deviation from "
                                            "the plan while the slider is held and overall, the states in which "
                                            "the simulated cable touches the robot, release included). Exit "
                                            "status 1 if a plan does not replay to its end.")
    bench.add_argument("suite", choices=["paper", "sim"])
    bench.add_argument("--out", default=None, help="output folder (default: out/paper, or out/sim for sim)")
    bench.add_argument("--tables", type=int, nargs="+", choices=[1, 2], default=[1, 2],
                       help="paper: which tables (default: 1 2; Table I about 3 minutes, Table II about 35)")
    bench.add_argument("--quick", action="store_true",
                       help="paper: Table I on benchmark 4, Table II one trial replayed for its first 300 states; "
                            f"sim: benchmark 4 replayed for its first {replays.QUICK_REPLAY_STATES} states (for the "
                            "tests)")
    add_ray_argument(bench, "each plan of Table I, each trial of Table II, each replay of sim")
    bench.add_argument("--quiet", action="store_true", help="no progress display")
    bench.set_defaults(run=run, output_folders=_output_folders)


def _out(args) -> str:
    return args.out or ("out/sim" if args.suite == "sim" else "out/paper")


def _output_folders(args):
    return [(_out(args), "--out")]
