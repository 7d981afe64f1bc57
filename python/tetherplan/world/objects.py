"""Manipulated objects: the tethered tool (with its tail point T and tail
normal υ) and the cable slider, as collision shapes in their own frame plus
a triangle mesh of the same body for grasp sampling.

Objects are YAML files (models/tools/NAME.yaml, or any path) listing
primitives (`cylinder`: radius, length, axis x|y|z; `box`: size; `sphere`:
radius; each with a centre) or naming a mesh file (STL/OBJ, read by trimesh)
with an optional scale. A tool also has `tail` and `tail_normal`, and may
give its `center_of_mass` (tool frame; by default the centroid of its body
at uniform density), which its table placements rest on.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from ..errors import TaskError
from ..geometry.bounds import coordinate_problem, size_problem
from ..geometry.mesh import load_mesh
from ..model.description import MODELS_DIR
from ..interrupts import import_trimesh

TOOLS_DIR = MODELS_DIR / "tools"
_AXIS_TO_Z = {  # rotation taking the local z axis (FCL's cylinder axis) onto the named axis
    "x": np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]]),
    "y": np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
    "z": np.eye(3),
}


@dataclass
class RigidObject:
    name: str
    shapes: list[dict]              # core shape dicts (kind, dims | vertices, triangles)
    offsets: list[np.ndarray]       # 4x4 pose of each shape in the object frame
    mass: float
    source: str
    # A hole through the object (the slider's, along which the cable runs),
    # in the object frame: jaws closing along it would press on the faces
    # it opens on and pinch what runs through.
    bore_axis: np.ndarray | None = None
    _mesh: object = field(default=None, repr=False)

    def mesh(self):
        """The body as one trimesh.Trimesh in the object frame."""
        if self._mesh is None:
            trimesh = import_trimesh()

            parts = []
            for shape, offset in zip(self.shapes, self.offsets):
                if shape["kind"] == "cylinder":
                    r, length = shape["dims"][:2]
                    parts.append(trimesh.creation.cylinder(radius=r, height=length, sections=64, transform=offset))
                elif shape["kind"] == "box":
                    parts.append(trimesh.creation.box(extents=shape["dims"], transform=offset))
                elif shape["kind"] == "sphere":
                    m = trimesh.creation.icosphere(subdivisions=3, radius=shape["dims"][0])
                    m.apply_transform(offset)
                    parts.append(m)
                else:
                    m = trimesh.Trimesh(vertices=shape["vertices"], faces=shape["triangles"], process=False)
                    m.apply_transform(offset)
                    parts.append(m)
            self._mesh = trimesh.util.concatenate(parts)
        return self._mesh

    def geometry_key(self) -> str:
        """A hash of the collision geometry (and the bore the grasps keep
        off), for caches."""
        h = hashlib.sha256()
        for shape, offset in zip(self.shapes, self.offsets):
            h.update(shape["kind"].encode())
            for key in ("dims", "vertices", "triangles"):
                if key in shape:
                    h.update(np.ascontiguousarray(shape[key], dtype=float).tobytes())
            h.update(np.ascontiguousarray(offset, dtype=float).tobytes())
        if self.bore_axis is not None:
            h.update(b"bore" + np.ascontiguousarray(self.bore_axis, dtype=float).tobytes())
        return h.hexdigest()[:16]


# m the cable runs straight out of the tail (its strain relief) before it
# can bend: a gripper on that stretch would pinch the cable at the tail or
# bend it hard against the palm, so no grasp may hold the tool there.
CABLE_EXIT = 0.05


@dataclass
class Tool(RigidObject):
    tail: np.ndarray = None         # T in the tool frame
    tail_normal: np.ndarray = None  # unit υ in the tool frame
    center_of_mass: np.ndarray = None  # in the tool frame
    cable_exit: float = CABLE_EXIT  # m of straight cable behind T that grasps keep clear of (0: none)

    def __post_init__(self):
        if self.center_of_mass is None:
            self.center_of_mass = body_centroid(self.mesh())

    def describe(self) -> dict:
        return {"name": self.name, "source": self.source, "tail": self.tail.tolist(),
                "tail_normal": self.tail_normal.tolist(), "mass": self.mass,
                "center_of_mass": self.center_of_mass.tolist(), "cable_exit": self.cable_exit}


def body_centroid(mesh) -> np.ndarray:
    """The centre of mass at uniform density: of the mesh where it encloses
    a volume, else of its convex hull (an open or inconsistent mesh has no
    inside to weigh)."""
    body = mesh if mesh.is_watertight and mesh.volume > 0 else mesh.convex_hull
    return np.asarray(body.center_mass, dtype=float)


def _fail(path, key, message):
    raise TaskError(f"{path}: {key}: {message}")


def _numbers(path, value, key, count):
    if not isinstance(value, (list, tuple)) or len(value) != count or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in value):
        _fail(path, key, f"expected {count} numbers, got {value!r}")
    return np.array(value, dtype=float)


def _positive(path, value, key):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) or value <= 0:
        _fail(path, key, f"expected a positive number, got {value!r}")
    return float(value)


def _point(path, value, key):
    """3 numbers within the work cell's scale (geometry/bounds.py)."""
    v = _numbers(path, value, key, 3)
    problem = coordinate_problem(v)
    if problem:
        _fail(path, key, problem)
    return v


def _length(path, value, key, what="size"):
    v = _positive(path, value, key)
    problem = size_problem(v, what)
    if problem:
        _fail(path, key, problem)
    return v


def _parse_shapes(path: Path, doc: dict):
    shapes, offsets = [], []
    if "mesh" in doc:
        mesh_path = path.parent / str(doc["mesh"])
        scale = doc.get("scale", 1.0)
        scale = [scale] * 3 if isinstance(scale, (int, float)) else scale
        scale = _numbers(path, scale, "scale", 3)
        if np.any(scale <= 0):
            _fail(path, "scale", f"expected positive scale factors, got {scale.tolist()}")
        vertices, faces = load_mesh(mesh_path, scale)
        shapes.append({"kind": "mesh", "vertices": vertices, "triangles": faces})
        offsets.append(np.eye(4))
    raw = doc.get("shapes", [])
    if not isinstance(raw, list):
        _fail(path, "shapes", "expected a list of shapes")
    for i, s in enumerate(raw):
        key = f"shapes[{i}]"
        if not isinstance(s, dict) or "kind" not in s:
            _fail(path, key, f"expected a mapping with a 'kind', got {s!r}")
        offset = np.eye(4)
        offset[:3, 3] = _point(path, s.get("center", [0, 0, 0]), f"{key}.center")
        kind = s["kind"]
        if kind == "cylinder":
            axis = s.get("axis", "z")
            if axis not in _AXIS_TO_Z:
                _fail(path, f"{key}.axis", f"expected x, y or z, got {axis!r}")
            offset[:3, :3] = _AXIS_TO_Z[axis]
            dims = [_length(path, s.get("radius"), f"{key}.radius", "radius"),
                    _length(path, s.get("length"), f"{key}.length", "length"), 0.0]
        elif kind == "box":
            size = _numbers(path, s.get("size"), f"{key}.size", 3)
            if np.any(size <= 0):
                _fail(path, f"{key}.size", f"every side must be positive, got {size.tolist()}")
            problem = size_problem(size)
            if problem:
                _fail(path, f"{key}.size", problem)
            dims = size.tolist()
        elif kind == "sphere":
            dims = [_length(path, s.get("radius"), f"{key}.radius", "radius"), 0.0, 0.0]
        else:
            _fail(path, f"{key}.kind", f"expected cylinder, box or sphere, got {kind!r}")
        shapes.append({"kind": kind, "dims": dims})
        offsets.append(offset)
    if not shapes:
        _fail(path, "shapes", "an object needs a mesh or at least one shape")
    return shapes, offsets


def _resolve(name_or_path) -> Path:
    candidate = Path(name_or_path)
    if candidate.suffix in (".yaml", ".yml") or candidate.exists():
        if not candidate.is_file():
            raise TaskError(f"{candidate}: object file not found")
        return candidate.resolve()
    builtin = TOOLS_DIR / f"{name_or_path}.yaml"
    if builtin.is_file():
        return builtin
    known = sorted(p.stem for p in TOOLS_DIR.glob("*.yaml"))
    raise TaskError(f"unknown tool or object {str(name_or_path)!r}: built-in ones are {', '.join(known)}")


def _read(path: Path) -> dict:
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskError(f"{path}: cannot read: {exc}") from None
    except yaml.YAMLError as exc:
        raise TaskError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(doc, dict):
        raise TaskError(f"{path}: expected a mapping at the top level")
    return doc


def load_object(name_or_path="slider") -> RigidObject:
    path = _resolve(name_or_path)
    doc = _read(path)
    shapes, offsets = _parse_shapes(path, doc)
    bore = None
    if doc.get("bore_axis") is not None:
        bore = _numbers(path, doc["bore_axis"], "bore_axis", 3)
        norm = np.linalg.norm(bore)
        # The planner and the simulation thread the cable along the slider's z.
        if norm == 0 or abs(abs(bore[2]) / norm - 1.0) > 1e-9:
            _fail(path, "bore_axis", f"expected the object's z axis ([0, 0, 1]), got {bore.tolist()}")
        bore = bore / norm
    return RigidObject(str(doc.get("name", path.stem)), shapes, offsets,
                       _positive(path, doc.get("mass", 0.1), "mass"), str(path), bore_axis=bore)


def load_tool(name_or_path="screwdriver") -> Tool:
    """A built-in tool by name or a tool YAML (primitives or a mesh file, plus
    `tail` and `tail_normal` in the tool frame)."""
    path = _resolve(name_or_path)
    doc = _read(path)
    shapes, offsets = _parse_shapes(path, doc)
    for key in ("tail", "tail_normal"):
        if key not in doc:
            _fail(path, key, "missing required key (a tool needs its cable connection)")
    tail = _point(path, doc["tail"], "tail")
    normal = _numbers(path, doc["tail_normal"], "tail_normal", 3)
    if np.linalg.norm(normal) < 1e-9:
        _fail(path, "tail_normal", "must not be zero")
    com = _point(path, doc["center_of_mass"], "center_of_mass") if doc.get("center_of_mass") is not None else None
    exit_length = doc.get("cable_exit", CABLE_EXIT)
    if isinstance(exit_length, bool) or exit_length != 0:
        exit_length = _length(path, exit_length, "cable_exit")
    tool = Tool(str(doc.get("name", path.stem)), shapes, offsets, _positive(path, doc.get("mass", 0.5), "mass"),
                str(path), tail=tail, tail_normal=normal / np.linalg.norm(normal), center_of_mass=com,
                cable_exit=float(exit_length))
    hull = tool.mesh().convex_hull
    if com is not None and hull.volume > 0 and not _inside_convex(hull, com):
        _fail(path, "center_of_mass", f"{com.tolist()} lies outside the tool's body (its convex hull)")
    return tool


def _inside_convex(hull, point, tolerance: float = 1e-9) -> bool:
    """Whether `point` is inside the convex mesh `hull` (on or behind every
    face's plane). trimesh's own `contains` casts rays through an rtree
    callback, in which a Ctrl-C is swallowed and the answer comes out wrong."""
    offsets = np.asarray(point, float) - hull.triangles[:, 0]
    return bool(np.all(np.einsum("ij,ij->i", offsets, hull.face_normals) <= tolerance))


def tool_from_mesh(mesh_path, tail, tail_normal, name=None, scale=1.0, mass=0.5) -> Tool:
    """A user tool straight from a mesh file (tool frame = the mesh's frame)."""
    vertices, faces = load_mesh(mesh_path, [scale] * 3)
    tail = np.asarray(tail, float)
    normal = np.asarray(tail_normal, float)
    if tail.shape != (3,) or normal.shape != (3,) or np.linalg.norm(normal) < 1e-9:
        raise ValueError("tail and tail_normal: expected 3 numbers each, normal non-zero")
    return Tool(name or Path(mesh_path).stem, [{"kind": "mesh", "vertices": vertices, "triangles": faces}],
                [np.eye(4)], float(mass), str(mesh_path), tail=tail, tail_normal=normal / np.linalg.norm(normal))
