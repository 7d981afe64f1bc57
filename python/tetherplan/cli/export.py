"""`tetherplan export`: a result's plan as a timed trajectory for both arms."""

from __future__ import annotations

from pathlib import Path

from ..errors import TaskError
from ..io.result import read_result
from ..io.trajectory import write_trajectory
from ..timing.parameterise import time_parameterise


def run(args) -> int:
    result = read_result(args.result)
    fmt = args.format or ("csv" if Path(args.out).suffix.lower() == ".csv" else "json")
    try:
        trajectory = time_parameterise(result, sample_period=args.period, velocity_scale=args.velocity_scale,
                                       acceleration_scale=args.acceleration_scale, force=args.force,
                                       source=str(args.result))
    except ImportError as exc:
        raise TaskError(f"export needs the toppra package: pip install 'tetherplan[export]' ({exc})") from exc
    path = write_trajectory(trajectory, args.out, fmt)
    m = trajectory["measured"]
    print(f"{args.result}: {trajectory['source']['states']} states timed to {trajectory['duration']:.2f} s "
          f"({len(trajectory['times'])} samples); peak velocity {m['max_velocity_ratio']:.2f}, acceleration "
          f"{m['max_acceleration_ratio']:.2f} of the limits; within {m['max_path_deviation_rad']:.1e} rad of "
          f"the planned path -> {path}")
    return 0


def add_parser(commands) -> None:
    export = commands.add_parser(
        "export", help="time a result's plan as a trajectory a robot can execute",
        description="Time-parameterise RESULT's joint path (TOPP-RA) for both arms on one clock: within the "
                    "URDF's joint velocity limits and the robot description's acceleration limits, through "
                    "the planned states in order (within 1e-3 rad of the path), at rest at both ends. Writes "
                    "a tetherplan.trajectory/1 JSON file (or CSV: time, positions, velocities, "
                    "accelerations). Needs the [export] extra.")
    export.add_argument("result", help="result file (JSON)")
    export.add_argument("--out", required=True, help="trajectory file to write")
    export.add_argument("--format", choices=["json", "csv"],
                        help="file format (default: from --out's suffix, else json)")
    export.add_argument("--period", type=float, default=0.01, help="seconds between samples (default 0.01)")
    export.add_argument("--velocity-scale", type=float, default=1.0,
                        help="fraction of the velocity limits to use (default 1)")
    export.add_argument("--acceleration-scale", type=float, default=1.0,
                        help="fraction of the acceleration limits to use (default 1)")
    export.add_argument("--force", action="store_true", help="time the states of a failed plan too")
    export.set_defaults(run=run, output_files=lambda a: [(a.out, "--out")])
