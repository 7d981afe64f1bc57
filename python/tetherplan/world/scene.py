"""tp.Scene: the work cell for collision checking and arm motion planning.

Robot links come from the URDF's collision elements (meshes are read with
trimesh and handed to the core as convex hulls); the table of SPEC §1 is
added by default; boxes, cylinders, spheres and meshes can be added; objects
can be attached to a hand; the cable is a polyline of capsules given per
query. All checking and planning runs in the C++ core.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .. import _core
from ..errors import MotionEndInvalid, PlanningError
from ..geometry import checks as check
from ..geometry.mesh import convex_hull, load_mesh, resolve_mesh_path
from ..model.robot import Robot

TABLE_TOP = 0.897
TABLE_THICKNESS = 0.03
TABLE_X = (0.19, 0.79)
TABLE_Y = (-0.45, 0.45)


@dataclass(frozen=True)
class Distance:
    distance: float          # 0 when in collision
    in_collision: bool
    pair: tuple[str, str]
    points: tuple[np.ndarray, np.ndarray]  # closest points, world frame, in pair order


def _pose_from(center, yaw=0.0) -> np.ndarray:
    pose = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    pose[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    pose[:3, 3] = center
    return pose


def _vector(value, n, name):
    return check.joint_vector(value, n, name)


def _positive(value, name):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name}: expected a positive number, got {value!r}")
    return float(value)


def _count(value, name, least):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least or value > 2**31 - 1:
        raise ValueError(f"{name}: expected a whole number >= {least}, got {value!r}")
    return int(value)


class Scene:
    """Collision scene of a robot in its work cell (SPEC §1)."""

    def __init__(self, robot: Robot, table: bool = True):
        if not isinstance(robot, Robot):
            raise ValueError(f"robot: expected a tp.Robot, got {type(robot).__name__}")
        self.robot = robot
        self._scene = _core.CollisionScene(robot.core)
        self._dof = [robot.dof(a) for a in robot.arms]
        self._add_robot_geometry()
        for a, b in robot.allowed_collisions():
            self._scene.allow_collision(a, b)
        if table:
            center = [(TABLE_X[0] + TABLE_X[1]) / 2, (TABLE_Y[0] + TABLE_Y[1]) / 2,
                      TABLE_TOP - TABLE_THICKNESS / 2]
            size = [TABLE_X[1] - TABLE_X[0], TABLE_Y[1] - TABLE_Y[0], TABLE_THICKNESS]
            self.add_box("table", center, size)
        self.set_cable()

    def _add_robot_geometry(self):
        for element in self.robot.core.collision_elements():
            shape = {"kind": element.kind, "dims": element.dims}
            if element.kind == "mesh":
                path = resolve_mesh_path(element.mesh_filename, self.robot.urdf_path)
                vertices, faces = convex_hull(*load_mesh(path, element.mesh_scale))
                shape = {"kind": "convex", "vertices": vertices, "triangles": faces}
            self._scene.add_link_shape(element.link, shape, np.asarray(element.origin))

    def _cable(self, cable):
        if cable is None:
            return None
        c = np.asarray(cable, dtype=float)
        if c.ndim != 2 or c.shape[1] != 3 or len(c) < 2:
            raise ValueError(f"cable: expected an (K >= 2, 3) polyline, got shape {c.shape}")
        if not np.all(np.isfinite(c)):
            raise ValueError("cable: contains NaN or inf")
        return c

    # -- obstacles and objects ---------------------------------------------
    def add_box(self, name: str, center, size, yaw: float = 0.0) -> None:
        center = _vector(center, 3, "center")
        size = _vector(size, 3, "size")
        if np.any(size <= 0):
            raise ValueError(f"size: every side must be positive, got {size.tolist()}")
        self.add_object(name, [{"kind": "box", "dims": size.tolist()}], _pose_from(center, float(yaw)))

    def add_cylinder(self, name: str, center, radius: float, length: float, yaw: float = 0.0) -> None:
        """A cylinder standing along z, centred at `center`."""
        center = _vector(center, 3, "center")
        shape = {"kind": "cylinder", "dims": [_positive(radius, "radius"), _positive(length, "length"), 0.0]}
        self.add_object(name, [shape], _pose_from(center, float(yaw)))

    def add_sphere(self, name: str, center, radius: float) -> None:
        center = _vector(center, 3, "center")
        self.add_object(name, [{"kind": "sphere", "dims": [_positive(radius, "radius"), 0, 0]}], _pose_from(center))

    def add_mesh(self, name: str, mesh, pose=None, scale=(1.0, 1.0, 1.0), convex: bool = False) -> None:
        """A triangle mesh from a file (STL/OBJ/...) or a (vertices, faces)
        pair. With ``convex`` its convex hull is checked as a solid; without,
        the surface itself (a body fully inside it is not a contact)."""
        vertices, faces = load_mesh(mesh, scale)
        if convex:
            vertices, faces = convex_hull(vertices, faces)
        pose = np.eye(4) if pose is None else check.pose(pose, "pose")
        shape = {"kind": "convex" if convex else "mesh", "vertices": vertices, "triangles": faces}
        self.add_object(name, [shape], pose)

    def add_object(self, name: str, shapes: list[dict], pose, offsets=None) -> None:
        """A rigid object of one or more shapes ({"kind": box|cylinder|sphere|
        capsule|mesh|convex, "dims": [...], "vertices", "triangles"}), each at
        an offset in the object frame, placed at `pose` in the world."""
        if not isinstance(name, str) or not name:
            raise ValueError(f"name: expected a non-empty string, got {name!r}")
        pose = check.pose(pose, "pose")
        offsets = [np.eye(4)] * len(shapes) if offsets is None else [check.pose(o, f"offsets[{i}]") for i, o in enumerate(offsets)]
        self._scene.add_object(name, list(shapes), offsets, pose)

    def move_object(self, name: str, pose) -> None:
        self._scene.set_object_pose(name, check.pose(pose, "pose"))

    def attach(self, name: str, arm: str, object_in_tcp, touch_links=None) -> None:
        """Fix object `name` in `arm`'s TCP frame; it is then not checked
        against `touch_links` (default: that arm's gripper fingers and body)."""
        self.robot.dof(arm)
        if touch_links is None:
            g = self.robot.gripper(arm)
            touch_links = list(g.finger_links + g.body_links) if g else []
        self._scene.attach_object(name, arm, check.pose(object_in_tcp, "object_in_tcp"), list(touch_links))

    def detach(self, name: str, q: Mapping | None = None) -> None:
        """Release `name` where the hand holds it with the arms at {arm:
        joints} (every arm at home by default)."""
        q = {a: self.robot.home(a) for a in self.robot.arms} if q is None else q
        self._scene.detach_object(name, self._by_arm(q, False))

    def remove(self, name: str) -> None:
        self._scene.remove_object(name)

    @property
    def objects(self) -> list[str]:
        return list(self._scene.object_names())

    def allow_collision(self, a: str, b: str) -> None:
        """Never check names `a` and `b` (links, objects, "cable") against each other."""
        self._scene.allow_collision(a, b)

    def disallow_collision(self, a: str, b: str) -> None:
        self._scene.disallow_collision(a, b)

    def set_cable(self, radius: float = 0.004, tail_trim: float = 0.03, ignore=(), robot_margin: float = 0.0) -> None:
        """Cable capsules: `radius`; the first `tail_trim` metres from the tail
        point T are not checked; names in `ignore` (e.g. the fingers holding
        the slider, the slider) are never checked against the cable; robot
        links must stay `robot_margin` clear of it too."""
        if not (np.isfinite(robot_margin) and robot_margin >= 0.0):
            raise ValueError(f"cable robot_margin must be a finite number >= 0, got {robot_margin}")
        self._scene.set_cable_options(_positive(radius, "radius"), float(tail_trim), list(ignore),
                                      float(robot_margin))

    # -- queries -------------------------------------------------------------
    # Planners pass joints keyed by arm name (`state_*`, `check_states`);
    # the positional forms take one array per arm in `robot.arms` order
    # (q_right, q_left on NEXTAGE), as SPEC §12 writes them.
    def _by_arm(self, qs, batch: bool) -> np.ndarray:
        """The core's joint vector (or (N, total dof) matrix): the arms'
        joints side by side in robot.arms order, from {arm: q}."""
        if not isinstance(qs, Mapping):
            raise ValueError(f"q: expected a mapping from arm name to joints, got {type(qs).__name__}")
        unknown = sorted(set(qs) - set(self.robot.arms))
        missing = [a for a in self.robot.arms if a not in qs]
        if unknown or missing:
            raise ValueError(f"q: expected joints for the arms {list(self.robot.arms)}, got {sorted(qs)}")
        if not batch:
            return np.concatenate([_vector(qs[a], n, f"q_{a}") for a, n in zip(self.robot.arms, self._dof)])
        rows = [check.joint_matrix(qs[a], n, f"q_{a}") for a, n in zip(self.robot.arms, self._dof)]
        if len({len(r) for r in rows}) != 1:
            raise ValueError(f"q: every arm needs the same number of states, got "
                             f"{ {a: len(r) for a, r in zip(self.robot.arms, rows)} }")
        return np.hstack(rows)

    def _positional(self, args, cable):
        """({arm: joints}, cable) from one joint array per arm in robot.arms
        order, optionally followed by the cable."""
        n = len(self.robot.arms)
        if len(args) == n + 1 and cable is None:
            args, cable = args[:n], args[n]
        if len(args) != n:
            raise ValueError(f"expected one joint array per arm {list(self.robot.arms)} (then optionally the "
                             f"cable), got {len(args)} arguments")
        return dict(zip(self.robot.arms, args)), cable

    def state_valid(self, q: Mapping, cable=None) -> bool:
        """True when nothing collides with the arms at {arm: joints}: self,
        other arm, table, obstacles, attached objects, and the cable polyline
        if given."""
        return bool(self._scene.is_valid(self._by_arm(q, False), self._cable(cable)))

    def state_collisions(self, q: Mapping, cable=None) -> list[tuple[str, str]]:
        """Every colliding pair at {arm: joints}, by name (links, objects, "cable")."""
        return [tuple(p) for p in self._scene.collisions(self._by_arm(q, False), self._cable(cable))]

    def check_states(self, qs: Mapping, cables=None):
        """Whole path in one call: {arm: (N, dof)} and optionally (N, K, 3)
        cable polylines. Returns (valid: (N,) bool, pairs: list of colliding
        pairs per state, empty where valid)."""
        q_all = self._by_arm(qs, True)
        if cables is not None:
            cables = np.asarray(cables, dtype=float)
            if cables.ndim != 3 or cables.shape[0] != len(q_all) or cables.shape[2] != 3:
                raise ValueError(f"cables: expected shape ({len(q_all)}, K, 3), got {cables.shape}")
            if not np.all(np.isfinite(cables)):
                raise ValueError("cables: contains NaN or inf")
        checked = self._scene.check_path(q_all, cables)
        return checked.valid, checked.collisions  # lists of (a, b) name tuples already

    def is_valid(self, *q, cable=None) -> bool:
        """`state_valid` with one joint vector per arm, in robot.arms order."""
        return self.state_valid(*self._positional(q, cable))

    def collisions(self, *q, cable=None) -> list[tuple[str, str]]:
        """`state_collisions` with one joint vector per arm, in robot.arms order."""
        return self.state_collisions(*self._positional(q, cable))

    def distance(self, *q, cable=None) -> Distance:
        """Smallest distance over all checked pairs, with the pair and the
        closest points (0 and in_collision when something collides); one
        joint vector per arm, in robot.arms order."""
        q, cable = self._positional(q, cable)
        d = self._scene.distance(self._by_arm(q, False), self._cable(cable))
        return Distance(float(d.distance), bool(d.in_collision), tuple(d.pair), (d.point_a, d.point_b))

    def check_path(self, *qs, cables=None):
        """`check_states` with one (N, dof) array per arm, in robot.arms order."""
        return self.check_states(*self._positional(qs, cables))

    @property
    def core(self):
        """The compiled collision scene (tetherplan._core.CollisionScene),
        for the core's whole-path queries."""
        return self._scene

    @property
    def check_count(self) -> int:
        return int(self._scene.check_count)

    @property
    def threads(self) -> int:
        """Threads a long `check_states` splits its states over (default: the
        machine's cores, or the TETHERPLAN_THREADS environment variable).
        The answer does not depend on it."""
        return int(self._scene.threads)

    @threads.setter
    def threads(self, count: int) -> None:
        self._scene.threads = _count(count, "Scene.threads", 1)

    # -- planning -------------------------------------------------------------
    def plan_arm(self, arm: str, q_start, q_goal, q_other, seed: int = 0, time_limit: float = 10.0,
                 resolution: float = 0.02, other_path=None, shortcut_rounds: int = 100,
                 tool_cable=None, max_nodes: int = 8000) -> np.ndarray:
        """A collision-free joint path of `arm` from q_start to q_goal with
        the other arm at q_other (or sweeping through the (M, dof) states of
        `other_path`, checked against each). RRT-Connect, shortcut, then
        discretised so that no joint moves more than `resolution` per state.
        The search grows at most `max_nodes` tree nodes, so that the same
        inputs and seed give the same path, or the same failure, on any
        machine; `time_limit` (s) only caps it. Raises tp.PlanningError.
        `tool_cable` = (tail in the TCP frame, its normal there, length,
        anchor): every state also checks the cable T -> T + length υ ->
        anchor with the scene's cable options. Four more entries, (K, 3)
        offsets in the TCP frame (K may be 0), a height, a centre and a
        radius: the cable may instead run T -> T + offset -> anchor, a state
        is valid when the cable along any one of the K + 1 stretches is
        clear, and a stretch whose end lies below the height, or farther
        than the radius from the centre (0: no bound), is not."""
        dof = self.robot.dof(arm)
        others = [a for a in self.robot.arms if a != arm]
        q_start = _vector(q_start, dof, "q_start")
        q_goal = _vector(q_goal, dof, "q_goal")
        other = others[0]
        q_other = _vector(q_other, self.robot.dof(other), "q_other")
        by_arm = {arm: q_start, other: q_other}
        q_all = np.concatenate([by_arm[a] for a in self.robot.arms])
        path_all = None
        if other_path is not None:
            op = check.joint_matrix(other_path, self.robot.dof(other), "other_path")
            path_all = np.vstack([np.concatenate([q_start if a == arm else row for a in self.robot.arms]) for row in op])
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed: expected a non-negative integer, got {seed!r}")
        result = _core.plan_arm(self._scene, arm, q_start, q_goal, q_all, path_all, _positive(resolution, "resolution"),
                                _positive(time_limit, "time_limit"), int(seed), int(shortcut_rounds),
                                None if tool_cable is None else tuple(tool_cable), _count(max_nodes, "max_nodes", 2))
        if result.status in (_core.PlanStatus.start_in_collision, _core.PlanStatus.goal_in_collision,
                             _core.PlanStatus.start_out_of_limits, _core.PlanStatus.goal_out_of_limits):
            raise MotionEndInvalid(f"{arm} arm: {result.reason}")
        if result.status != _core.PlanStatus.ok:
            raise PlanningError(f"{arm} arm: {result.reason}")
        return result.path


def shape_distance(shape_a: dict, pose_a, shape_b: dict, pose_b) -> tuple[float, bool]:
    """(distance, in_collision) of two posed shapes through the core's FCL
    path (shape dicts as in Scene.add_object). For diagnostics and tests."""
    d = _core.shape_distance(shape_a, check.pose(pose_a, "pose_a"), shape_b, check.pose(pose_b, "pose_b"))
    return float(d.distance), bool(d.in_collision)


