"""Task files (format ``tetherplan.task/1``): robot, tool, cable, the tool's
start pose, goal poses, obstacles and planner options, in YAML.

``load_task(path)`` reads a file, validates it against the JSON Schema in
``schemas/task.schema.json`` plus semantic checks (rotations, references,
paths, cable plausibility) and returns a fully resolved :class:`Task`.
``Task.to_dict()`` echoes it with every default filled in (JSON-safe; poses
as position + quaternion xyzw), the form result files embed; writing that
dict back to YAML and loading it gives the same task.

Every problem raises ``tetherplan.TaskError`` naming the file, the line
where known, the key path and what was expected, e.g.
``bench1.yaml:12: goals[0].position: expected 3 numbers, got 'high'``.
See docs/task_format.md.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..errors import TaskError
from ..geometry.bounds import (
    MAX_OBSTACLES,
    MAX_SIZE,
    MAX_TASK_BYTES,
    coordinate_problem,
    size_problem,
)
from ..geometry.transforms import (
    nearest_rotation,
    pose_to_dict,
    quaternion_to_matrix,
    rotation_between,
)
from ..model.description import MODELS_DIR
from ..model.robot import Robot
from ..world.objects import load_object, load_tool
from .task_source import (  # noqa: F401 (schema re-exported)
    SCHEMA_PATH,
    DictSource,
    Source,
    schema,
    short_repr,
    validate_schema,
)

FORMAT = "tetherplan.task/1"
GOALS_FORMAT = "tetherplan.goals/1"
TOOLS_DIR = MODELS_DIR / "tools"

# SPEC §1 / §3 defaults.
BALANCER_ANCHOR = (0.45, 0.0, 1.80)
# The table's far left corner and 1.1 m: from the default start the cable
# leaves the tool away from the tool arm (SPEC §1's near right corner hangs
# it onto the tool at the first held state; README, "Planning a task").
FIXED_ANCHOR = (0.79, 0.45, 0.907)
FIXED_LENGTH = 1.1
# Height of the tail point T when the tool hangs at rest from the balancer
# (docs/task_format.md, "The rest pose"): T at (0.45, 0, 1.30), the tool
# centre at 1.19, its tip at 1.08, the slider centre 0.15 above T at 1.45,
# the height of the paper's manipulability reference point (0.40, 0, 1.45).
REST_HEIGHT = 1.30
# The rest orientation for the default tool: tool +x (tail -> tip) along
# world -z, tool y along world +y, so tool z along world +x.
REST_ROTATION = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])

CABLE_DEFAULTS = {"length": 1.5, "radius": 0.004, "slack_model": "catenary"}
PLANNER_DEFAULTS = {
    "alpha_s": 0.12,            # SPEC §6.1: slider candidate distance along υ
    "threshold_deg": 30.0,      # SPEC §4.7: bound on A_cc
    "resolution": 0.02,         # rad, max joint step of discretised paths
    # RRT-Connect's budget per query, in tree nodes: the same task and seed
    # give the same plan on a fast machine and on a loaded one.
    # About 0.7 s of a hard query on a fast 2-core machine, 2 s on a slow
    # one; time_limit only caps a query on a machine slower still.
    "rrt_nodes": 8000,
    "time_limit": 10.0,         # s per RRT-Connect query or timed bridge: only a cap (the budgets are nodes)
    "time_budget": 60.0,        # s for the whole plan, every planner: a failure after minutes helps nobody
    "holding_arm": "right",     # the arm handling the tool in OMMS / CMMS
    "approach_distance": 0.08,  # SPEC §5: pre-grasp offset along the approach axis
    "slider_clearance": 0.05,   # SPEC §6.1: z_min = table top + this
    # O+C: m the held cable keeps from the robot beyond its radius (the
    # cable arm's own hand excepted). A cable that bends through the slider
    # and sags strays about a centimetre from the straight segments planned.
    "cable_robot_clearance": 0.015,
    # Regrasps through table placements (fixed cable end only): "auto" where
    # no single grasp plans, true always, false never.
    "regrasp": "auto",
}
SLIDER_REST = 0.15
RESERVED_OBJECT_NAMES = {"table", "tool", "slider", "cable"}
ROTATION_TOLERANCE = 1e-6


# ---------------------------------------------------------------------------
# Poses


def _finite(src, parts, values):
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        src.fail(parts, f"expected finite numbers, got {short_repr(values)}")
    return arr


def _coordinates(src, parts, values):
    """Finite numbers within the work cell's scale (geometry/bounds.py)."""
    arr = _finite(src, parts, values)
    problem = coordinate_problem(arr)
    if problem:
        src.fail(parts, f"{problem} ({short_repr(values)})")
    return arr


def _size(src, parts, values, what="size"):
    """Finite sizes (lengths, radii) within the work cell's scale."""
    arr = _finite(src, parts, values)
    problem = size_problem(arr, what)
    if problem:
        src.fail(parts, f"{problem} ({short_repr(values)})")
    return arr


def _pose(src: Source, parts, d: dict) -> np.ndarray:
    parts = tuple(parts)
    pose = np.eye(4)
    pose[:3, 3] = _coordinates(src, parts + ("position",), d["position"])
    if "quaternion" in d:
        q = _finite(src, parts + ("quaternion",), d["quaternion"])
        n = np.linalg.norm(q)
        if n < 1e-9:
            src.fail(parts + ("quaternion",), f"expected a non-zero quaternion [x, y, z, w], got {short_repr(d['quaternion'])}")
        pose[:3, :3] = quaternion_to_matrix(q / n)
    else:
        r = _finite(src, parts + ("rotation",), d["rotation"])
        err = np.abs(r.T @ r - np.eye(3)).max()
        if err > ROTATION_TOLERANCE:
            src.fail(parts + ("rotation",), f"expected an orthonormal 3x3 matrix (rows of a rotation), "
                                            f"but |RᵀR - I| = {err:.3g} > {ROTATION_TOLERANCE:g}")
        if np.linalg.det(r) < 0:
            src.fail(parts + ("rotation",), "expected a rotation, got a reflection (determinant -1)")
        pose[:3, :3] = nearest_rotation(r)
    return pose


def rest_pose(tail, tail_normal, anchor_xy=BALANCER_ANCHOR[:2], height=REST_HEIGHT) -> np.ndarray:
    """The tool hanging at rest: tail normal υ straight up (world +z), the
    tail point T at (anchor x, anchor y, height). For the default tool
    (υ = -x) this is tool +x down, tool y along world +y."""
    tail = np.asarray(tail, float)
    r = rotation_between(REST_ROTATION @ np.asarray(tail_normal, float), [0.0, 0.0, 1.0]) @ REST_ROTATION
    pose = np.eye(4)
    pose[:3, :3] = r
    pose[:3, 3] = np.array([anchor_xy[0], anchor_xy[1], height]) - r @ tail
    return pose


# ---------------------------------------------------------------------------
# The task


@dataclass(frozen=True)
class Cable:
    mode: str                 # balancer | fixed
    anchor: np.ndarray        # B (balancer) or F (fixed end), world frame
    length: float             # total cable length (fixed mode)
    radius: float
    slack_model: str          # fixed mode, S -> F: catenary | straight | laid | rope

    def to_dict(self) -> dict:
        return {"mode": self.mode, "anchor": [float(v) for v in self.anchor], "length": self.length,
                "radius": self.radius, "slack_model": self.slack_model}


@dataclass(eq=False)
class Task:
    name: str
    robot: str                              # built-in robot name or absolute description path
    tool: str                               # built-in tool name or absolute tool YAML path
    slider: str                             # built-in object name or absolute YAML path
    cable: Cable
    slider_rest: float                      # slider centre this far above T along T -> anchor
    rest_height: float                      # z of T in the default initial pose
    initial_tool_pose: np.ndarray           # 4x4, tool frame in the world
    goals: list[tuple[str, np.ndarray]]     # (name, 4x4), in order
    obstacles: list[dict]                   # {name, type, center, size | radius, length, yaw}
    planner: dict                           # PLANNER_DEFAULTS keys, all filled
    seed: int
    source: str | None = None               # absolute path of the task file
    description: str | None = None
    tool_tail: np.ndarray = field(default=None, repr=False)         # T in the tool frame
    tool_tail_normal: np.ndarray = field(default=None, repr=False)  # υ in the tool frame
    goal_set: str | None = field(default=None, repr=False)          # catalogue used for refs (info only)
    goal_refs: list = field(default_factory=list, repr=False)       # catalogue number per goal, or None

    # -- convenience -----------------------------------------------------
    @property
    def goal_poses(self) -> np.ndarray:
        """(K, 4, 4) goal poses in order."""
        return np.array([p for _, p in self.goals])

    @property
    def goal_names(self) -> list[str]:
        return [n for n, _ in self.goals]

    def tail_point(self, tool_pose) -> np.ndarray:
        """T in the world for a tool pose."""
        tool_pose = np.asarray(tool_pose, float)
        return tool_pose[:3, :3] @ self.tool_tail + tool_pose[:3, 3]

    def slider_rest_direction(self) -> np.ndarray:
        """Unit direction from the initial T to the resting slider: along the
        taut cable T -> B with a balancer; with a fixed end the cable's first
        stretch leaves the tail along υ (it then hangs to F)."""
        if self.cable.mode == "fixed":
            d = self.initial_tool_pose[:3, :3] @ self.tool_tail_normal
        else:
            d = self.cable.anchor - self.tail_point(self.initial_tool_pose)
        return d / np.linalg.norm(d)

    def slider_rest_position(self) -> np.ndarray:
        """Centre of the resting slider: slider_rest from the initial T (slider_rest_direction)."""
        return self.tail_point(self.initial_tool_pose) + self.slider_rest * self.slider_rest_direction()

    def load_robot(self):
        return Robot.load(self.robot)

    def load_tool(self):
        return load_tool(self.tool)

    def load_slider(self):
        return load_object(self.slider)

    def add_obstacles(self, scene) -> None:
        """Add the task's obstacles to a tp.Scene."""
        for o in self.obstacles:
            if o["type"] == "box":
                scene.add_box(o["name"], o["center"], o["size"], yaw=o["yaw"])
            elif o["type"] == "cylinder":
                scene.add_cylinder(o["name"], o["center"], o["radius"], o["length"], yaw=o["yaw"])
            else:
                scene.add_sphere(o["name"], o["center"], o["radius"])

    # -- echo -------------------------------------------------------------
    def to_dict(self) -> dict:
        """The task with every default filled in, JSON-serialisable; poses as
        position + quaternion (x, y, z, w). Loading it again (from YAML or
        JSON) gives an equal Task."""
        d = {
            "format": FORMAT,
            "name": self.name,
        }
        if self.description is not None:
            d["description"] = self.description
        if self.source is not None:
            d["source"] = self.source
        d.update({
            "robot": self.robot,
            "tool": self.tool,
            "slider": self.slider,
            "cable": self.cable.to_dict(),
            "slider_rest": self.slider_rest,
            "rest_height": self.rest_height,
            "initial_tool_pose": pose_to_dict(self.initial_tool_pose),
            "goals": [{"name": n, **pose_to_dict(p)} for n, p in self.goals],
            "obstacles": [dict(o, center=list(o["center"]), **({"size": list(o["size"])} if "size" in o else {}))
                          for o in self.obstacles],
            "planner": dict(self.planner),
            "seed": self.seed,
        })
        return d

    def __eq__(self, other) -> bool:
        """Same task (``source`` and reference bookkeeping aside), numbers equal to 1e-9."""
        if not isinstance(other, Task):
            return NotImplemented
        a, b = self.to_dict(), other.to_dict()
        a.pop("source", None)
        b.pop("source", None)
        return _close(a, b)


def _close(a, b, tol=1e-9) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k], tol) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_close(x, y, tol) for x, y in zip(a, b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool) and not isinstance(b, bool):
        return abs(a - b) <= tol * max(1.0, abs(a), abs(b))
    return a == b


# ---------------------------------------------------------------------------
# Resolution of names and paths


def _is_path(value: str) -> bool:
    return "/" in value or "\\" in value or value.endswith((".yaml", ".yml"))


def _resolve_robot(src: Source, value: str) -> str:
    parts = ("robot",)
    if _is_path(value):
        path = (src.directory / value).resolve()
        if not path.is_file():
            src.fail(parts, f"robot description file not found: {path} (relative paths are relative to the task file)")
        return str(path)
    if (MODELS_DIR / value / f"{value}.yaml").is_file():
        return value
    known = sorted(p.name for p in MODELS_DIR.iterdir() if (p / f"{p.name}.yaml").is_file())
    src.fail(parts, f"unknown robot {value!r}: built-in robots are {', '.join(known)}; a path must end in .yaml")


def _resolve_object(src: Source, key: str, value: str) -> str:
    if _is_path(value):
        path = (src.directory / value).resolve()
        if not path.is_file():
            src.fail((key,), f"{key} file not found: {path} (relative paths are relative to the task file)")
        return str(path)
    if (TOOLS_DIR / f"{value}.yaml").is_file():
        return value
    known = sorted(p.stem for p in TOOLS_DIR.glob("*.yaml"))
    src.fail((key,), f"unknown {key} {value!r}: built-in objects are {', '.join(known)}; a path must end in .yaml")


def _read_source(path: Path, display: str) -> Source:
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise TaskError(f"{display}: file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskError(f"{display}: cannot read: {exc}") from None
    return Source(display, path.resolve().parent, text)


@lru_cache(maxsize=32)
def _catalogue_cached(path: str, mtime: float, display: str):
    src = _read_source(Path(path), display)
    if not isinstance(src.data, dict):
        src.fail((), "expected a goal catalogue mapping (format, goals)")
    if src.data.get("format") != GOALS_FORMAT:
        src.fail(("format",), f"expected {GOALS_FORMAT!r}, got {src.data.get('format')!r}")
    validate_schema(src.data, src, "#/$defs/goal_catalogue")
    goals = []
    for i, g in enumerate(src.data["goals"]):
        goals.append((str(g.get("name", f"g{i + 1}")), _pose(src, ("goals", i), g)))
    names = [n for n, _ in goals]
    for i, n in enumerate(names):
        if names.index(n) != i:
            src.fail(("goals", i, "name"), f"duplicate goal name {n!r} (also goal {names.index(n) + 1})")
    return goals


def load_goal_catalogue(path) -> list[tuple[str, np.ndarray]]:
    """A goal catalogue (format tetherplan.goals/1): [(name, 4x4)], goal N
    being entry N-1."""
    p = Path(path)
    if not p.is_file():
        raise TaskError(f"{path}: file not found")
    return [(n, m.copy()) for n, m in _catalogue_cached(str(p.resolve()), p.stat().st_mtime, str(path))]


# ---------------------------------------------------------------------------
# Loading


def load_task(path, allow_large: bool = False) -> Task:
    """Read, validate and resolve a task file. Raises TaskError. Files over
    MAX_TASK_BYTES or with more than MAX_OBSTACLES obstacles are refused
    before they are parsed or validated unless ``allow_large``."""
    display = str(path)
    p = Path(path)
    if not allow_large:
        try:
            size = p.stat().st_size
        except OSError:
            size = 0  # _read_source names the problem
        if size > MAX_TASK_BYTES:
            raise TaskError(f"{display}: the file is {size:,} bytes, over the limit of {MAX_TASK_BYTES:,} bytes "
                            f"for a task file (pass --allow-large, or allow_large=True, to read it anyway)")
    src = _read_source(p, display)
    return _build(src, default_name=p.stem, source=str(p.resolve()), allow_large=allow_large)


def task_from_dict(data: dict, name: str = "task", base_dir=".", allow_large: bool = False) -> Task:
    """A task from an already parsed mapping (e.g. a result file's echo);
    relative paths are taken relative to ``base_dir``."""
    src = DictSource(f"<{name}>", Path(base_dir).resolve(), data)
    return _build(src, default_name=name, source=None, allow_large=allow_large)


def _read_cable(src: Source, data: dict) -> Cable:
    """The cable block, defaults filled in."""
    c = data.get("cable", {})
    mode = c.get("mode", "balancer")
    anchor_default = BALANCER_ANCHOR if mode == "balancer" else FIXED_ANCHOR
    anchor = _coordinates(src, ("cable", "anchor"), c.get("anchor", anchor_default))
    length_default = CABLE_DEFAULTS["length"] if mode == "balancer" else FIXED_LENGTH
    length = float(_size(src, ("cable", "length"), c.get("length", length_default), "length"))
    radius = float(_size(src, ("cable", "radius"), c.get("radius", CABLE_DEFAULTS["radius"]), "radius"))
    return Cable(mode, anchor, length, radius, c.get("slack_model", CABLE_DEFAULTS["slack_model"]))


def _read_goals(src: Source, data: dict):
    """(goals, catalogue numbers or None per goal, the catalogue path): poses
    given inline, or by number or name from the task's goal_set."""
    catalogue, goal_set = None, None
    if "goal_set" in data:
        gs = (src.directory / data["goal_set"]).resolve()
        if not gs.is_file():
            src.fail(("goal_set",), f"goal catalogue not found: {gs} (relative paths are relative to the task file)")
        goal_set = str(gs)
        catalogue = load_goal_catalogue(gs)
    goals, refs = [], []
    for i, g in enumerate(data["goals"]):
        parts = ("goals", i)
        if isinstance(g, dict) and "position" in g:
            goals.append((str(g.get("name", f"g{i + 1}")), _pose(src, parts, g)))
            refs.append(None)
            continue
        ref = g["ref"] if isinstance(g, dict) else g
        ref_parts = parts + ("ref",) if isinstance(g, dict) else parts
        if catalogue is None:
            src.fail(ref_parts, f"goal reference {ref!r} needs a goal catalogue: add goal_set: PATH to the task")
        if isinstance(ref, int):
            if not 1 <= ref <= len(catalogue):
                src.fail(ref_parts, f"goal {ref} is not in {data['goal_set']} (it has goals 1 to {len(catalogue)})")
            number = ref
        else:
            names = [n for n, _ in catalogue]
            if ref not in names:
                close = difflib.get_close_matches(ref, names, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                src.fail(ref_parts, f"no goal named {ref!r} in {data['goal_set']}{hint}")
            number = names.index(ref) + 1
        name, pose = catalogue[number - 1]
        if isinstance(g, dict) and "name" in g:
            name = str(g["name"])
        goals.append((name, pose.copy()))
        refs.append(number)
    return goals, refs, goal_set


def _read_obstacles(src: Source, data: dict) -> list[dict]:
    """The obstacles, named, with their numbers checked."""
    obstacles, names = [], set()
    for i, o in enumerate(data.get("obstacles", [])):
        parts = ("obstacles", i)
        name = str(o.get("name", f"obstacle{i + 1}"))
        if name in RESERVED_OBJECT_NAMES:
            src.fail(parts + ("name",), f"{name!r} is reserved (used by the scene); choose another name")
        if name in names:
            src.fail(parts + ("name",), f"duplicate obstacle name {name!r}")
        names.add(name)
        kind = o.get("type", "box")
        entry = {"name": name, "type": kind,
                 "center": [float(v) for v in _coordinates(src, parts + ("center",), o["center"])]}
        if kind == "box":
            entry["size"] = [float(v) for v in _size(src, parts + ("size",), o["size"])]
        if kind == "cylinder":
            entry["radius"] = float(_size(src, parts + ("radius",), o["radius"], "radius"))
            entry["length"] = float(_size(src, parts + ("length",), o["length"], "length"))
        if kind == "sphere":
            entry["radius"] = float(_size(src, parts + ("radius",), o["radius"], "radius"))
        else:
            entry["yaw"] = float(_finite(src, parts + ("yaw",), o.get("yaw", 0.0)))
        obstacles.append(entry)
    return obstacles


def _read_planner(src: Source, data: dict) -> dict:
    """The planner options over PLANNER_DEFAULTS, numbers checked."""
    planner = dict(PLANNER_DEFAULTS)
    for k, v in data.get("planner", {}).items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            _finite(src, ("planner", k), v)
            if k in _PLANNER_LENGTHS:
                _size(src, ("planner", k), v, "length")
            if k in _PLANNER_RANGES:
                lo, hi, unit = _PLANNER_RANGES[k]
                if not lo <= v <= hi:
                    src.fail(("planner", k), f"expected a value in [{lo:g}, {hi:g}] {unit}, got {v!r}")
            v = int(v) if k in _PLANNER_COUNTS else float(v)
        planner[k] = v
    return planner


# Planner options that are lengths in the work cell (bounded as sizes), and
# the others' ranges: a resolution far below a milliradian makes the
# discretised paths millions of states long.
_PLANNER_LENGTHS = ("alpha_s", "approach_distance")
_PLANNER_RANGES = {"resolution": (1e-3, 0.5, "rad"), "slider_clearance": (0.0, MAX_SIZE, "m"),
                   "cable_robot_clearance": (0.0, 0.1, "m")}
_PLANNER_COUNTS = ("rrt_nodes",)


def _build(src: Source, default_name: str, source: str | None, allow_large: bool = False) -> Task:
    data = src.data
    if data is None:
        src.fail((), f"the file is empty; a task needs at least format: {FORMAT} and goals")
    if not isinstance(data, dict):
        src.fail((), f"expected a mapping of task keys at the top level, got {short_repr(data)}")
    if "format" not in data:
        src.fail(("format",), f"missing required key (expected format: {FORMAT})")
    if data["format"] != FORMAT:
        src.fail(("format",), f"expected {FORMAT!r}, got {short_repr(data['format'])}; this version of tetherplan "
                              f"reads {FORMAT} task files")
    obstacles_given = data.get("obstacles")
    if not allow_large and isinstance(obstacles_given, list) and len(obstacles_given) > MAX_OBSTACLES:
        src.fail(("obstacles",), f"{len(obstacles_given):,} obstacles, over the limit of {MAX_OBSTACLES:,} "
                                 f"for a task (pass --allow-large, or allow_large=True, to plan it anyway)")
    validate_schema(data, src)

    robot = _resolve_robot(src, data.get("robot", "nextage"))
    tool_name = _resolve_object(src, "tool", data.get("tool", "screwdriver"))
    slider = _resolve_object(src, "slider", data.get("slider", "slider"))

    try:
        tool = load_tool(tool_name)
    except TaskError as exc:
        src.fail(("tool",), f"cannot load the tool: {exc}")

    cable = _read_cable(src, data)
    mode, anchor = cable.mode, cable.anchor

    slider_rest = float(_size(src, ("slider_rest",), data.get("slider_rest", SLIDER_REST), "length"))
    rest_height = float(_coordinates(src, ("rest_height",), data.get("rest_height", REST_HEIGHT)))

    # Initial pose
    if "initial_tool_pose" in data:
        initial = _pose(src, ("initial_tool_pose",), data["initial_tool_pose"])
    else:
        xy = anchor[:2] if mode == "balancer" else BALANCER_ANCHOR[:2]
        initial = rest_pose(tool.tail, tool.tail_normal, xy, rest_height)

    goals, refs, goal_set = _read_goals(src, data)
    obstacles = _read_obstacles(src, data)
    planner = _read_planner(src, data)
    seed = int(data.get("seed", 0))

    task = Task(name=str(data.get("name", default_name)), robot=robot, tool=tool_name, slider=slider,
                cable=cable, slider_rest=slider_rest, rest_height=rest_height, initial_tool_pose=initial,
                goals=goals, obstacles=obstacles, planner=planner, seed=seed, source=source,
                description=data.get("description"), tool_tail=np.asarray(tool.tail, float),
                tool_tail_normal=np.asarray(tool.tail_normal, float), goal_set=goal_set, goal_refs=refs)
    _check_cable(src, data, task)
    if planner["regrasp"] is True and cable.mode != "fixed":
        src.fail(("planner", "regrasp"), "true needs cable.mode: fixed (a balancer's pull would lift a tool "
                                          f"placed on the table off it), got cable.mode: {cable.mode}")
    return task


def _check_cable(src: Source, data: dict, task: Task) -> None:
    """The cable must be plausible at the start and at every goal: below the
    balancer (it pulls the cable upwards), or within reach of the fixed end."""
    anchor = task.cable.anchor
    poses = [(("initial_tool_pose",) if "initial_tool_pose" in data else ("rest_height",) if "rest_height" in data
              else ("cable", "anchor"), "the initial pose", task.initial_tool_pose)]
    poses += [(("goals", i), f"goal {task.goals[i][0]!r}", p) for i, (_, p) in enumerate(task.goals)]
    for parts, what, pose in poses:
        t = task.tail_point(pose)
        if task.cable.mode == "balancer":
            if t[2] >= anchor[2] - 1e-9:
                src.fail(parts, f"the tail point T of {what} is at z = {t[2]:.3f}, not below the balancer "
                                f"anchor (z = {anchor[2]:.3f}): the balancer cable must go up from T")
        else:
            dist = float(np.linalg.norm(anchor - t))
            if dist > task.cable.length:
                src.fail(parts, f"the tail point T of {what} is {dist:.3f} m from the fixed cable end "
                                f"{anchor.tolist()}, more than the cable length {task.cable.length}")
    reach = float(np.linalg.norm(anchor - task.tail_point(task.initial_tool_pose)))
    if task.slider_rest >= reach:
        src.fail(("slider_rest",), f"{task.slider_rest} m along the cable is beyond its anchor "
                                   f"({reach:.3f} m from T at the start)")
