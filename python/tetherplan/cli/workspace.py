"""`tetherplan workspace`: reachability and the slider's manipulability around the balancer (SPEC §8)."""

from __future__ import annotations

from tqdm import tqdm

from ..analysis.workspace import Box, analyse, jobs, write_outputs
from ..model.robot import Robot
from .bench import add_ray_argument


def run(args) -> int:
    robot = Robot.load(args.robot)
    box = Box(step=0.1 if args.quick else 0.05)
    with tqdm(total=jobs(robot, box), desc="workspace", unit=" batch", disable=args.quiet or None,
              leave=False) as bar:
        analysis = analyse(robot, box, progress=bar.update, ray=args.ray)
    out = write_outputs(analysis, args.out)
    print(f"{robot.name}: {analysis['omega_cells']} cells reached by both arms (grid {box.step} m); best (x, y) "
          f"{tuple(analysis['best_xy'])} with {analysis['best_count']} z cells")
    print(f"  at the reference {tuple(analysis['reference'])}: M_p {analysis['M_p']:.4f}, G_p {analysis['G_p']} of "
          f"{analysis['slider_grasps']} slider grasps; M >= 0.8 M_p and G >= 0.5 G_p within "
          f"{analysis['sphere_radius']:.2f} m")
    print(f"  -> {out / 'workspace.json'}, columns.png, manipulability_slice.png, grasps_slice.png")
    return 0


def add_parser(commands) -> None:
    workspace = commands.add_parser(
        "workspace", help="reachability and slider manipulability around the balancer (SPEC 8)",
        description="Reachability of both arms on a 0.05 m grid (any of six hand orientations), the (x, y) "
                    "columns ranked by the z cells both arms reach, and the expected manipulability M and "
                    "feasible slider grasps G around the reference point (0.40, 0, 1.45), with the radius "
                    "within which M >= 0.8 M_p and G >= 0.5 G_p. Writes workspace.json and three heat maps.")
    workspace.add_argument("--robot", default="nextage", help="built-in robot name or robot description YAML")
    workspace.add_argument("--out", default="out/workspace", help="output folder (default: out/workspace)")
    workspace.add_argument("--quick", action="store_true", help="a 0.1 m grid (a quick look, and the tests)")
    add_ray_argument(workspace, "the IK batches")
    workspace.add_argument("--quiet", action="store_true", help="no progress display")
    workspace.set_defaults(run=run, output_folders=lambda a: [(a.out, "--out")])
