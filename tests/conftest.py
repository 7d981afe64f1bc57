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
