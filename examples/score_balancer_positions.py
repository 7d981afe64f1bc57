"""Score candidate balancer positions for a work cell: under a balancer at
B the tool hangs with its tail 0.50 below B and the slider rests 0.15 above
the tail, where the second hand must take it. For each candidate this
prints the slider hand's expected manipulability M and its count G of
IK-feasible slider grasps at that rest point and at six points 0.10 m
around it (the cable is steered there), worst case first: the paper's
criterion (SPEC §8) for where to mount the balancer.

    python examples/score_balancer_positions.py [--robot nextage] [--height 1.80]
        [--candidates 0.35,0 0.45,0 0.45,-0.15 ...] [--out out/examples]
"""

import argparse
import json
from pathlib import Path

import numpy as np

import tetherplan as tp
from tetherplan.analysis.workspace import slider_grasp_sample, slider_manipulability

TAIL_BELOW_B = 0.50     # the tool's tail hangs this far below the balancer (rest height 1.30 under 1.80)
SLIDER_ABOVE_T = 0.15   # the resting slider, above the tail
AROUND = 0.10           # m, the neighbourhood the slider works in
DEFAULT_CANDIDATES = ["0.30,0", "0.40,0", "0.45,0", "0.55,0", "0.45,0.15", "0.45,-0.15"]


def neighbourhood(centre):
    offsets = np.vstack([np.zeros(3), AROUND * np.eye(3), -AROUND * np.eye(3)])
    return np.asarray(centre) + offsets


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="nextage")
    parser.add_argument("--height", type=float, default=1.80, help="z of the balancer anchor B (m)")
    parser.add_argument("--candidates", nargs="+", default=DEFAULT_CANDIDATES, help="x,y of B (m)")
    parser.add_argument("--out", type=Path, default=Path("out/examples"))
    args = parser.parse_args(argv)
    try:
        candidates = [tuple(float(v) for v in c.split(",")) for c in args.candidates]
    except ValueError:
        parser.error(f"--candidates: expected x,y pairs such as 0.45,0, got {args.candidates}")
    if any(len(c) != 2 for c in candidates):
        parser.error(f"--candidates: expected x,y pairs such as 0.45,0, got {args.candidates}")

    robot = tp.Robot.load(args.robot)
    grasps, database_size = slider_grasp_sample(robot)
    rest_z = args.height - TAIL_BELOW_B + SLIDER_ABOVE_T
    points = np.vstack([neighbourhood([x, y, rest_z]) for x, y in candidates])
    M, G = slider_manipulability(robot, points, grasps)      # one batch for all candidates
    M, G = M.reshape(len(candidates), -1), G.reshape(len(candidates), -1)

    rows = [{"balancer": [x, y, args.height], "slider_rest": [x, y, rest_z], "M_rest": float(m[0]),
             "G_rest": int(g[0]), "M_worst": float(m.min()), "G_worst": int(g.min())}
            for (x, y), m, g in zip(candidates, M, G)]
    rows.sort(key=lambda r: (-r["M_worst"], -r["G_worst"]))   # the worst point of the neighbourhood decides
    print(f"slider grasps tried per point: {len(grasps)} of {database_size}; neighbourhood {AROUND} m")
    print(f"{'balancer x, y':>14s} {'M rest':>8s} {'G rest':>7s} {'M worst':>8s} {'G worst':>8s}")
    for r in rows:
        x, y, _ = r["balancer"]
        print(f"{x:6.2f}, {y:6.2f} {r['M_rest']:8.4f} {r['G_rest']:7d} {r['M_worst']:8.4f} {r['G_worst']:8d}")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "balancer_scores.json").write_text(json.dumps(rows, indent=1) + "\n")
    best = rows[0]["balancer"]
    print(f"best: B = ({best[0]:.2f}, {best[1]:.2f}, {best[2]:.2f}); wrote {args.out / 'balancer_scores.json'}")


if __name__ == "__main__":
    main()
