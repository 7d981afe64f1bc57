"""`tetherplan check` of the tool's table placements, from the file alone:
each placement rests on the table top, over the table, with the centre of
mass inside the polygon the tool stands on (a convex hull of its lowest
points, computed here by a monotone chain rather than by the planner's
routine), and the tool lies exactly there, unmoving, in every state that
says it rests there. Collisions of the placed tool are the per-state
PyBullet pass's."""

from __future__ import annotations

import numpy as np

from .bullet_world import TABLE, TABLE_TOP

ON_TABLE = 0.005          # m: the lowest point of a placed tool at most this above the table top
INTO_TABLE = 1e-4         # m: ... and at most this below it
SUPPORT_BAND = 2e-5       # m above the lowest point: the points the tool stands on (a face is flat to rounding)
MIN_MARGIN = 0.003        # m the centre of mass must project inside the support polygon
RIM_POINTS = 128          # points per cylinder rim
POSE_TOLERANCE = 1e-6


def _shape_points(shape, offset) -> np.ndarray:
    """Points of one shape's boundary that include its extreme points in
    any direction (up to the rims' sampling), in the tool frame."""
    kind, dims = shape["kind"], shape.get("dims")
    if kind in ("mesh", "convex"):
        local = np.asarray(shape["vertices"], float)
    elif kind == "box":
        half = np.asarray(dims, float) / 2
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    elif kind == "cylinder":
        r, length = float(dims[0]), float(dims[1])
        a = np.linspace(0, 2 * np.pi, RIM_POINTS, endpoint=False)
        rim = np.column_stack([r * np.cos(a), r * np.sin(a)])
        local = np.vstack([np.column_stack([rim, np.full(len(a), z)]) for z in (-length / 2, length / 2)])
    else:   # a sphere stands on one point: it is never a stable support
        r = float(dims[0])
        g = np.linspace(-1, 1, 9)
        d = np.array([[x, y, z] for x in g for y in g for z in g if abs(x) + abs(y) + abs(z) > 0])
        local = r * d / np.linalg.norm(d, axis=1, keepdims=True)
    offset = np.asarray(offset, float)
    return local @ offset[:3, :3].T + offset[:3, 3]


def tool_points(tool: dict) -> np.ndarray:
    return np.vstack([_shape_points(s, o) for s, o in zip(tool["shapes"], tool["offsets"])])


def _hull_2d(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (Andrew's monotone chain)."""
    pts = sorted(set(map(tuple, np.round(points, 12))))
    if len(pts) < 3:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def inside_margin(polygon_points: np.ndarray, point: np.ndarray) -> float:
    """Signed distance of `point` inside the convex hull of the points
    (negative outside; -inf if the hull has no area)."""
    hull = _hull_2d(np.asarray(polygon_points, float))
    if len(hull) < 3:
        return -np.inf
    edges = np.roll(hull, -1, axis=0) - hull
    lengths = np.linalg.norm(edges, axis=1)
    if (lengths < 1e-12).any():
        return -np.inf
    # For a counter-clockwise polygon the inside is to the left of every edge.
    left = (edges[:, 0] * (point[1] - hull[:, 1]) - edges[:, 1] * (point[0] - hull[:, 0])) / lengths
    return float(left.min())


def placement_problems(tool: dict, pose: np.ndarray) -> list[str]:
    """What is wrong with the tool resting at `pose`; empty if it rests."""
    out = []
    points = tool_points(tool) @ pose[:3, :3].T + pose[:3, 3]
    low = points[:, 2].min()
    if low < TABLE_TOP - INTO_TABLE:
        out.append(f"the tool reaches {TABLE_TOP - low:.4f} m into the table")
    elif low > TABLE_TOP + ON_TABLE:
        out.append(f"the tool's lowest point is {low - TABLE_TOP:.4f} m above the table: it does not rest on it")
    support = points[points[:, 2] < low + SUPPORT_BAND]
    x0, x1 = TABLE["center"][0] - TABLE["size"][0] / 2, TABLE["center"][0] + TABLE["size"][0] / 2
    y0, y1 = TABLE["center"][1] - TABLE["size"][1] / 2, TABLE["center"][1] + TABLE["size"][1] / 2
    if ((support[:, 0] < x0) | (support[:, 0] > x1) | (support[:, 1] < y0) | (support[:, 1] > y1)).any():
        out.append("the tool stands partly off the table")
    com = pose[:3, :3] @ np.asarray(tool["center_of_mass"], float) + pose[:3, 3]
    margin = inside_margin(support[:, :2], com[:2])
    if margin < MIN_MARGIN:
        out.append(f"not stable: the centre of mass projects {margin:.4f} m inside the polygon it stands on "
                   f"(at least {MIN_MARGIN} m needed)")
    return out


def check_placements(result: dict, report) -> None:
    placements = result.get("placements") or []
    for k, placement in enumerate(placements):
        for problem in placement_problems(result["tool"], np.asarray(placement["pose"], float)):
            report.add(f"placement {k}: {problem}")
    used = set()
    for i, s in enumerate(result["states"]):
        k = s.get("placement")
        if k is None:
            continue
        used.add(k)
        err = np.abs(np.asarray(s["tool_pose"], float) - np.asarray(placements[k]["pose"], float)).max()
        if err > POSE_TOLERANCE:
            report.add(f"state {i}: the tool is {err:.2e} away from placement {k}, where it rests")
    for k in sorted(set(range(len(placements))) - used):
        report.add(f"placement {k}: no state rests the tool there")
    report.checked["placements"] = len(placements)
