"""`tetherplan bench paper`: the paper's Tables I and II and Fig. 8."""

from __future__ import annotations

from pathlib import Path

from tqdm import tqdm

from ..analysis.sweep import LOCAL
from ..paper import table2
from ..paper.reproduce import PLANNERS, QUICK_BENCHMARKS, reproduce
from .outputs import MANIFEST, Outputs, clear_previous, write_manifest


def run(args) -> int:
    out, ok, written = Path(args.out), True, []
    # The files of the previous run into this folder go first, so that old
    # and new results never mix; this run's are listed in its manifest.
    clear_previous(out)
    outputs = getattr(args, "outputs", None) or Outputs([out])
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
                                            "balancer-less trials with a box at a seeded random place, O and O+C, "
                                            "judged by the planner's cable model and in the simulation) into a "
                                            "folder. Exit status 1 if a result fails the checker.")
    bench.add_argument("suite", choices=["paper"])
    bench.add_argument("--out", default="out/paper", help="output folder (default: out/paper)")
    bench.add_argument("--tables", type=int, nargs="+", choices=[1, 2], default=[1, 2],
                       help="which tables (default: 1 2; Table I about 3 minutes, Table II about 35)")
    bench.add_argument("--quick", action="store_true",
                       help="Table I on benchmark 4, Table II one trial replayed for its first 300 states (for the "
                            "tests)")
    add_ray_argument(bench, "each plan of Table I and each trial of Table II")
    bench.add_argument("--quiet", action="store_true", help="no progress display")
    bench.set_defaults(run=run, output_folders=lambda a: [(a.out, "--out")])
