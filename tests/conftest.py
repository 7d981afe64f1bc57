import numpy as np
import pytest

import tetherplan as tp


@pytest.fixture(scope="session")
def nextage():
    return tp.Robot.load("nextage")


def random_configurations(robot, arm, count, seed):
    lo, hi = robot.limits(arm)
    rng = np.random.default_rng(seed)
    return lo + (hi - lo) * rng.random((count, len(lo)))


DOWN = "[[0, 0, 1], [0, 1, 0], [-1, 0, 0]]"        # tool tip (+x) pointing down
FORWARD = "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]"
SMALL_TASK = f"""format: tetherplan.task/1
name: small
goals:
  - {{name: down, position: [0.40, -0.10, 1.15], rotation: {DOWN}}}
  - {{name: forward, position: [0.45, -0.05, 1.20], rotation: {FORWARD}}}
seed: 3
"""
