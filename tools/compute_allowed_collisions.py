"""Sample a robot's allowed-collision matrix and store it in its robot
description (replacing an earlier generated block). Usage:

    .venv/bin/python tools/compute_allowed_collisions.py nextage --samples 20000
"""

import argparse
from pathlib import Path

import tetherplan as tp
from tetherplan.model.allowed_collisions import ALLOWED_BLOCK_MARKER, format_block
from tetherplan.world.allowed_sampling import sample_allowed_pairs


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot", help="built-in robot name or description path")
    parser.add_argument("--samples", type=int, default=20000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    robot = tp.Robot.load(args.robot)
    pairs = sample_allowed_pairs(robot, args.samples, args.seed)
    path = Path(robot.description.path)
    text = path.read_text()
    if ALLOWED_BLOCK_MARKER in text:
        text = text[: text.index(ALLOWED_BLOCK_MARKER)]
    path.write_text(text.rstrip("\n") + "\n\n" + format_block(pairs, args.samples, args.seed))
    kinds = {k: sum(1 for p in pairs if p[2] == k) for k in ("adjacent", "always", "never")}
    print(f"{path}: {len(pairs)} allowed pairs {kinds}")


if __name__ == "__main__":
    main()
