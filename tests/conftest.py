import fcntl
import hashlib
import json
from pathlib import Path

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


# -- plans shared by the whole run ---------------------------------------------
# Planning the paper's benchmarks dominates the suite, and several files need
# the same plans. `planned` keeps each result on disk, keyed by the task (every
# default filled in), the planner and the code that planned it, so that the
# xdist workers and later runs of unchanged code share it. Tests about the
# planning itself (determinism, retries, failures) call plan_task directly.

def _code_version() -> str:
    import tetherplan
    from tetherplan import _core

    package = Path(tetherplan.__file__).parent
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*")):
        if path.is_file() and path.suffix in (".py", ".yaml", ".urdf", ".json", ".stl", ".obj"):
            digest.update(str(path.relative_to(package)).encode())
            digest.update(path.read_bytes())
    digest.update(Path(_core.__file__).read_bytes())
    return digest.hexdigest()[:16]


@pytest.fixture(scope="session")
def planned(request):
    """planned(task, planner) -> result dict, planned once per code version."""
    from tetherplan.planners.registry import plan_task

    folder = Path(request.config.cache.mkdir("tetherplan-plans")) / _code_version()
    folder.mkdir(parents=True, exist_ok=True)

    def plan(task, planner):
        task = tp.load_task(task) if not isinstance(task, tp.Task) else task
        d = task.to_dict()
        d.pop("source", None)
        key = hashlib.sha256(json.dumps([d, planner], sort_keys=True).encode()).hexdigest()[:24]
        path = folder / f"{key}.json"
        with open(folder / f"{key}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)   # another worker may be planning it
            if not path.is_file():
                tmp = path.with_suffix(".tmp")
                tmp.write_text(json.dumps(plan_task(task, planner)))
                tmp.replace(path)
        return json.loads(path.read_text())   # each caller its own copy to change

    return plan
