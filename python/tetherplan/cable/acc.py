"""Cable angle accumulation A_cc (SPEC §4; the reasoning is in
docs/angle_accumulation.md).

The metric itself runs in the C++ core, one call per state sequence; this
module checks arguments, derives the per-grasp inputs (side axis u, grasp
angle β from the gripper's collision geometry) and returns numpy arrays.

    u = side_axis(tool_in_tcp, tail, tail_normal, hand_point=...)
    beta = grasp_angle(robot, "right", tool_in_tcp, tail, tail_normal)
    r = angle_accumulation(tool_poses, anchors, tail, tail_normal, u, beta)
    r.acc.max() > ACC_THRESHOLD      # the planner's bound
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field

import numpy as np

from .. import _core
from ..geometry import checks as check
from ..geometry.mesh import convex_hull, load_mesh, resolve_mesh_path

# The planner's bound on A_cc (SPEC §4.7, the paper's 30 degrees).
ACC_THRESHOLD = math.radians(30.0)

# The default tool of SPEC §3, in its frame Σt.
DEFAULT_TAIL = (-0.11, 0.0, 0.0)
DEFAULT_TAIL_NORMAL = (-1.0, 0.0, 0.0)

# A hand point closer than this to the tail axis gives no usable side. The
# antipodal grasps of a round tool put the TCP on the axis up to the
# tessellation of the grasp sampler (up to 1.1 mm for the default
# screwdriver mesh), which would turn noise into a side.
SIDE_AXIS_MIN_OFFSET = 0.005

MAX_DEPTH = 12  # bisection levels per sparse interval (see the C++ AccOptions)


@dataclass(frozen=True)
class AccResult:
    """Per state (N each, radians): bending b, signed φ in (−π, π], unwrapped
    Φ, A_cc and its two terms. `subdivisions`: intervals i−1 → i over which
    the cable direction turned by 45° or more and were bisected through the interpolated motion
    (`midpoints` interpolated states in all); `unresolved`: how many of them
    stayed ambiguous, listed by their end state i in `unresolved_steps`."""

    bending: np.ndarray
    phi: np.ndarray
    phi_unwrapped: np.ndarray
    acc: np.ndarray
    acc_ee: np.ndarray
    acc_tool: np.ndarray
    subdivisions: int
    unresolved: int
    midpoints: int = 0
    unresolved_steps: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    def __len__(self) -> int:
        return len(self.acc)

    @property
    def max_acc(self) -> float:
        return float(self.acc.max()) if len(self.acc) else 0.0


_array = check.real_array


def _vector3(value, name: str) -> np.ndarray:
    v = _array(value, name, "3 numbers")
    if v.shape != (3,):
        raise ValueError(f"{name}: expected shape (3,), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: contains NaN or inf: {v.tolist()}")
    return v


def _number(value, name: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected a number, got {value!r}") from exc
    if not math.isfinite(x):
        raise ValueError(f"{name}: must be finite, got {x}")
    return x


def _points(value, name: str, count: int | None = None, finite: bool = True) -> np.ndarray:
    p = _array(value, name, "an (N, 3) array of points")
    if p.ndim != 2 or p.shape[1] != 3 or (count is not None and p.shape[0] != count):
        want = "(N, 3)" if count is None else f"({count}, 3), one per tool pose"
        raise ValueError(f"{name}: expected shape {want}, got {p.shape}")
    if finite:
        bad = ~np.all(np.isfinite(p), axis=1)
        if bad.any():
            raise ValueError(f"{name}[{int(np.argmax(bad))}]: contains NaN or inf")
    return p


def _inverse(pose: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = pose[:3, :3].T
    out[:3, 3] = -pose[:3, :3].T @ pose[:3, 3]
    return out


def angle_accumulation(tool_poses, anchors, tail, tail_normal, side_axis, beta,
                       max_depth: int = MAX_DEPTH) -> AccResult:
    """A_cc along a state sequence, in one core call.

    tool_poses: (N, 4, 4) the tool frame Σt in the world, per state.
    anchors: (N, 3) the first cable anchor per state, world (slider centre S
        when held, else the balancer B or the fixed point F).
    tail, tail_normal: T and υ in Σt (υ is normalised).
    side_axis: u in Σt, perpendicular to υ (see `side_axis`).
    beta: the grasp angle, in (0, π/2] (see `grasp_angle`).
    max_depth: bisection levels for sparse intervals (0 disables bisection:
        every step turning the cable by 45° or more is then reported unresolved).
    """
    # Shapes here; NaN/inf and rigidity per state in the core, in the same
    # words as check.pose_stack but without numpy's passes over the batch.
    poses = _array(tool_poses, "tool_poses", "an (N, 4, 4) array of transforms")
    if poses.ndim != 3 or poses.shape[1:] != (4, 4):
        raise ValueError(f"tool_poses: expected shape (N, 4, 4), got {poses.shape}")
    points = _points(anchors, "anchors", len(poses), finite=False)
    tail = _vector3(tail, "tail")
    normal = _vector3(tail_normal, "tail_normal")
    u = _vector3(side_axis, "side_axis")
    beta = _number(beta, "beta")
    if not 0.0 < beta <= math.pi / 2 + 1e-12:
        raise ValueError(f"beta: must be in (0, pi/2], got {beta}")
    if isinstance(max_depth, bool) or not isinstance(max_depth, (int, np.integer)) or not 0 <= max_depth <= 30:
        raise ValueError(f"max_depth: expected an integer in [0, 30], got {max_depth!r}")
    r = _core.angle_accumulation(poses, points, tail, normal, u, beta, int(max_depth))
    steps = np.asarray(r.unresolved_steps, dtype=int)
    return AccResult(
        bending=r.bending, phi=r.phi, phi_unwrapped=r.phi_unwrapped, acc=r.acc,
        acc_ee=r.acc_ee, acc_tool=r.acc_tool, subdivisions=int(r.subdivisions),
        unresolved=len(steps), midpoints=int(r.midpoints), unresolved_steps=steps,
    )


def side_axis(tool_in_tcp, tail, tail_normal, hand_point=None,
              min_offset: float = SIDE_AXIS_MIN_OFFSET) -> np.ndarray:
    """u (unit, in Σt, ⟂ υ) for a grasp given as `tool_in_tcp` (Σt in the
    TCP frame): the direction from the tail axis towards the hand.

    SPEC §4.3 takes the TCP origin as the hand's position. `hand_point`
    (xyz in the TCP frame) names another point of the hand; it is needed
    when the TCP lies on the tail axis, as it does for every centred grasp
    across a round tool: e.g. the flange centre (0, 0, -tcp_from_flange)
    puts u on the palm's side. Raises ValueError when the point is within
    `min_offset` of the tail axis.
    """
    pose = check.pose(tool_in_tcp, "tool_in_tcp")
    point_in_tcp = np.zeros(3) if hand_point is None else _vector3(hand_point, "hand_point")
    min_offset = _number(min_offset, "min_offset")
    if min_offset <= 0.0:
        raise ValueError(f"min_offset: must be positive, got {min_offset}")
    tail = _vector3(tail, "tail")
    normal = _vector3(tail_normal, "tail_normal")
    point_in_tool = _inverse(pose) @ np.append(point_in_tcp, 1.0)
    try:
        return np.asarray(_core.side_axis(point_in_tool[:3], tail, normal, min_offset))
    except _core.TailAxisError as exc:
        # The core's message names its own argument first ("hand_point: ..."); ours names the grasp.
        detail = str(exc).partition(":")[2]
        what = "the TCP" if hand_point is None else f"hand_point {point_in_tcp.tolist()}"
        raise ValueError(
            f"tool_in_tcp: {what}{detail}; pass hand_point, a point of the "
            "hand off that axis in TCP coordinates (e.g. the flange centre (0, 0, -tcp_from_flange))"
        ) from None


# -- grasp angle β -------------------------------------------------------

# Gripper surface samples in the TCP frame, per robot and (arm, density):
# the gripper links are rigid relative to the TCP, so every grasp reuses them.
_gripper_cache: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _box_surface(dims, n: int) -> np.ndarray:
    """Half the budget on the 12 edges (the least bending to a box is always
    reached on an edge, unless the box straddles the cable axis), the rest on
    face grids."""
    h = np.asarray(dims, float) / 2.0
    per_edge = max(2, n // 24)
    t = np.linspace(-1.0, 1.0, per_edge)
    chunks = []
    for k in range(3):
        i, j = [a for a in range(3) if a != k]
        for si in (-1.0, 1.0):
            for sj in (-1.0, 1.0):
                p = np.zeros((per_edge, 3))
                p[:, k] = t * h[k]
                p[:, i] = si * h[i]
                p[:, j] = sj * h[j]
                chunks.append(p)
    m = max(1, int(round(math.sqrt(n / 12.0))))
    g = np.linspace(-1.0, 1.0, m + 2)[1:-1]
    gi, gj = (a.ravel() for a in np.meshgrid(g, g))
    for k in range(3):
        i, j = [a for a in range(3) if a != k]
        for s in (-1.0, 1.0):
            p = np.zeros((len(gi), 3))
            p[:, k] = s * h[k]
            p[:, i] = gi * h[i]
            p[:, j] = gj * h[j]
            chunks.append(p)
    return np.concatenate(chunks)


def _cylinder_surface(radius: float, length: float, n: int) -> np.ndarray:
    """URDF cylinder, axis z: both rims densely, side lines and cap rings."""
    count = max(8, n // 8)
    angle = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
    circle = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    heights = np.concatenate([[-0.5, 0.5], np.linspace(-0.5, 0.5, max(1, round(n / (4 * count))) + 2)[1:-1]])
    side = np.concatenate([np.column_stack([radius * circle, np.full(count, z * length)]) for z in heights])
    rings = np.linspace(0.0, 1.0, max(1, round(n / (8 * count))) + 1, endpoint=False)[1:]
    caps = [np.array([[0.0, 0.0, -0.5 * length], [0.0, 0.0, 0.5 * length]])]
    for s in rings:
        for z in (-0.5 * length, 0.5 * length):
            caps.append(np.column_stack([s * radius * circle, np.full(count, z)]))
    return np.concatenate([side] + caps)


def _sphere_surface(radius: float, n: int) -> np.ndarray:
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    theta = np.pi * (1.0 + math.sqrt(5.0)) * k
    rho = np.sqrt(1.0 - z * z)
    return radius * np.column_stack([rho * np.cos(theta), rho * np.sin(theta), z])


def _mesh_surface(element: dict, urdf_path: str, n: int) -> np.ndarray:
    """The convex hull's vertices plus area-weighted samples of its faces
    (fixed seed): the hull, as the collision scene uses it."""
    vertices, faces = convex_hull(*load_mesh(resolve_mesh_path(element.mesh_filename, urdf_path),
                                             element.mesh_scale))
    extra = max(0, n - len(vertices))
    if extra == 0 or len(faces) == 0:
        return vertices
    tri = vertices[faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    rng = np.random.default_rng(0)
    pick = rng.choice(len(faces), size=extra, p=area / area.sum())
    a, b = rng.random((2, extra))
    flip = a + b > 1.0
    a[flip], b[flip] = 1.0 - a[flip], 1.0 - b[flip]
    t = tri[pick]
    samples = t[:, 0] + a[:, None] * (t[:, 1] - t[:, 0]) + b[:, None] * (t[:, 2] - t[:, 0])
    return np.concatenate([vertices, samples])


def _gripper_points_in_tcp(robot, arm: str, points_per_shape: int) -> np.ndarray:
    per_robot = _gripper_cache.setdefault(robot, {})
    key = (arm, points_per_shape)
    if key in per_robot:
        return per_robot[key]
    g = robot.gripper(arm)
    if g is None:
        raise ValueError(f"arm: {arm!r} has no gripper in the robot description, so no grasp angle")
    links = set(g.finger_links) | set(g.body_links)
    # Any configuration of the arm will do: its gripper links are rigid with
    # respect to the TCP; the fingers are held open, as the Robot keeps them.
    poses = robot.link_poses({arm: robot.home(arm)})
    tcp_inverse = _inverse(poses[robot.tcp_link(arm)])
    chunks = []
    for e in robot.core.collision_elements():
        if e.link not in links:
            continue
        kind, dims = e.kind, e.dims
        if kind == "box":
            local = _box_surface(dims, points_per_shape)
        elif kind == "cylinder":
            local = _cylinder_surface(dims[0], dims[1], points_per_shape)
        elif kind == "sphere":
            local = _sphere_surface(dims[0], points_per_shape)
        else:
            local = _mesh_surface(e, robot.urdf_path, points_per_shape)
        m = tcp_inverse @ poses[e.link] @ np.asarray(e.origin)
        chunks.append(local @ m[:3, :3].T + m[:3, 3])
    points = np.concatenate(chunks) if chunks else np.zeros((0, 3))
    points.setflags(write=False)
    per_robot[key] = points
    return points


def gripper_points(robot, arm: str, tool_in_tcp, points_per_shape: int = 300) -> np.ndarray:
    """(M, 3) samples of the arm's gripper surface (finger and body links'
    collision shapes, fingers open) in the tool frame Σt of the grasp."""
    if isinstance(points_per_shape, bool) or not isinstance(points_per_shape, (int, np.integer)) \
            or points_per_shape < 8:
        raise ValueError(f"points_per_shape: expected an integer >= 8, got {points_per_shape!r}")
    pose = check.pose(tool_in_tcp, "tool_in_tcp")
    in_tcp = _gripper_points_in_tcp(robot, arm, int(points_per_shape))
    m = _inverse(pose)
    return in_tcp @ m[:3, :3].T + m[:3, 3]


def grasp_angle(robot, arm: str, tool_in_tcp, tail, tail_normal, points_per_shape: int = 300) -> float:
    """β for a grasp (SPEC §4.5): the least bending angle ∠(υ, p − T) at
    which the straight cable from T reaches the gripper, over samples p of
    the gripper's collision surface, clamped to (0, π/2]. With the default
    density it is within about 0.1 degree of the dense limit."""
    return grasp_angle_of_points(gripper_points(robot, arm, tool_in_tcp, points_per_shape), tail, tail_normal)


def grasp_angle_of_points(points, tail, tail_normal) -> float:
    """β from given gripper surface points (M, 3) in Σt: min ∠(υ, p − T),
    clamped to [MIN_GRASP_ANGLE, π/2]; π/2 when no point is on the cable's
    side of T (or there are none). Points at T itself are skipped."""
    points = _points(points, "points")
    tail = _vector3(tail, "tail")
    normal = _vector3(tail_normal, "tail_normal")
    return float(_core.grasp_angle(points, tail, normal))


# β never goes below this (SPEC: β > 0): a gripper on the unbent cable.
MIN_GRASP_ANGLE = float(_core.MIN_GRASP_ANGLE)


__all__ = [
    "ACC_THRESHOLD", "AccResult", "angle_accumulation", "side_axis", "grasp_angle", "grasp_angle_of_points",
    "gripper_points", "MIN_GRASP_ANGLE",
    "DEFAULT_TAIL", "DEFAULT_TAIL_NORMAL", "SIDE_AXIS_MIN_OFFSET",
]
