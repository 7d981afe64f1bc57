"""Reference solvers and timed entry points for benchmarks.

Planners never use these; they exist so that benchmarks can compare the
core's solvers against established ones on identical inputs, with the time
of each solve measured inside C++ (no Python call overhead).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import checks as check
from ..model.robot import Robot, ik_options, rng_seed_value


@dataclass
class TimedIk:
    q: np.ndarray          # (N, dof), NaN rows where the solve failed
    success: np.ndarray    # (N,) bool
    attempts: np.ndarray   # (N,) restarts used
    seconds: np.ndarray    # (N,) wall time of each solve, failures included


def ik_batch_timed(robot: Robot, arm: str, poses, solver: str = "tetherplan", rng_seed: int = 0,
                   **options) -> TimedIk:
    """Solve every pose with ``solver``: "tetherplan" (the core's LM solver)
    or "kdl_nr_jl" (KDL's ChainIkSolverPos_NR_JL inside the same restart
    loop and attempt budget)."""
    robot.dof(arm)
    poses = check.pose_stack(poses, "poses")
    opts = ik_options(options)
    if solver == "tetherplan":
        out = robot.core.ik_batch(arm, poses, None, rng_seed_value(rng_seed), **opts)
    elif solver == "kdl_nr_jl":
        opts.pop("time_limit")
        out = robot.core.ik_batch_kdl_nr_jl(arm, poses, rng_seed_value(rng_seed), **opts)
    else:
        raise ValueError(f"solver: expected 'tetherplan' or 'kdl_nr_jl', got {solver!r}")
    return TimedIk(out.q, out.success, out.attempts, out.seconds)
