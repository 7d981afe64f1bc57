"""The scale of a work cell: bounds on every number that reaches geometry,
and on how much of it a task may ask for (docs/task_format.md, "Bounds").

A robot cell is a few metres across. Coordinates, sizes, radii and lengths
far outside that scale are not meaningful and are not representable either:
a box 1e308 m long has an infinite bounding sphere, so every overlap test
with it fails and it disappears from the scene; an anchor at z = 1e20 makes
cable directions overflow. The task reader, the object and mesh readers and
the checker all use the limits here, so that nothing the checker accepts is
something the planner could not represent.
"""

from __future__ import annotations

import numpy as np

# |x|, |y|, |z| of any position (goals, start pose, anchors, obstacle
# centres, tool and mesh points), metres.
MAX_COORDINATE = 100.0
# The largest size, radius or length of anything, metres.
MAX_SIZE = 100.0
# The smallest: below a tenth of a millimetre a shape is thinner than the
# tolerances of the collision checks (GJK, the checker's penetration depth).
MIN_SIZE = 1e-4

# Without --allow-large: the largest task file and the most obstacles. A
# task within them loads in about a second; the broadphase keeps planning
# near the empty scene's time up to many more (benchmarks/scale.py).
MAX_TASK_BYTES = 4_000_000
MAX_OBSTACLES = 5_000

SEED_MAX = 2**63 - 1


def coordinate_problem(values) -> str | None:
    """None when every value is a finite coordinate within MAX_COORDINATE,
    else what is wrong."""
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        return "expected finite numbers"
    worst = float(np.abs(arr).max(initial=0.0))
    if worst > MAX_COORDINATE:
        return (f"expected coordinates within ±{MAX_COORDINATE:g} m (the scale of a work cell), "
                f"got {worst:.6g}")
    return None


def size_problem(values, what: str = "size") -> str | None:
    """None when every value is a size in [MIN_SIZE, MAX_SIZE] metres, else
    what is wrong."""
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        return "expected finite numbers"
    if arr.size and float(arr.max()) > MAX_SIZE:
        return f"expected a {what} of at most {MAX_SIZE:g} m (the scale of a work cell), got {float(arr.max()):.6g}"
    if arr.size and float(arr.min()) < MIN_SIZE:
        return f"expected a {what} of at least {MIN_SIZE:g} m, got {float(arr.min()):.6g}"
    return None
