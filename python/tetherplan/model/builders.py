"""URDF builders: robots assembled at load time from files another package
ships, so that the repository holds only this code and a description YAML.

A description with ``urdf_builder: NAME`` gets its URDF from
``build_urdf(NAME, description_dir)``. The result is written once into a
cache directory (``$TETHERPLAN_CACHE``, else ``~/.cache/tetherplan``) under a
name that carries a hash of the builder version and of its inputs, so a
changed builder or an upgraded source package yields a new file instead of a
stale one.
"""

from __future__ import annotations

import copy
import hashlib
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Callable


class UnknownBuilderError(KeyError):
    # KeyError's str() is the repr of its argument; keep the message readable
    # when robot_description.py embeds it in a TaskError.
    def __str__(self) -> str:
        return str(self.args[0])


def build_urdf(builder: str, description_dir: Path) -> Path:
    """Path of the (cached) URDF assembled by ``builder``."""
    try:
        make = _BUILDERS[builder]
    except KeyError:
        raise UnknownBuilderError(
            f"unknown URDF builder {builder!r}; known builders: {', '.join(sorted(_BUILDERS))}"
        ) from None
    return make(Path(description_dir))


# -- cache -----------------------------------------------------------------

def cache_dir() -> Path:
    return Path(os.environ.get("TETHERPLAN_CACHE") or Path.home() / ".cache" / "tetherplan")


def _cached(stem: str, key: str, produce: Callable[[], str]) -> Path:
    """``cache_dir()/stem-HASH.urdf``, produced only when missing. The text is
    written to a temporary file in the same directory and renamed into place,
    so concurrent loads never see a half-written file (the loser of a race
    simply replaces an identical file)."""
    digest = hashlib.sha256(key.encode()).hexdigest()[:12]
    directory = cache_dir()
    target = directory / f"{stem}-{digest}.urdf"
    if target.is_file():
        return target
    directory.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as out:
            out.write(produce())
        os.chmod(tmp, 0o644)  # mkstemp makes it private; the cache is shared
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


# -- URDF helpers ----------------------------------------------------------

def _origin(parent: ET.Element, xyz, rpy=(0.0, 0.0, 0.0)) -> ET.Element:
    return ET.SubElement(parent, "origin", xyz=" ".join(f"{v:.10g}" for v in xyz),
                         rpy=" ".join(f"{v:.10g}" for v in rpy))


def _fixed_joint(robot: ET.Element, name: str, parent: str, child: str, xyz, rpy) -> None:
    joint = ET.SubElement(robot, "joint", name=name, type="fixed")
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    _origin(joint, xyz, rpy)


def _link(robot: ET.Element, name: str, mass: float, shapes=()) -> ET.Element:
    """A link with its inertial frame at the link origin (PyBullet reports a
    base's pose at its inertial frame, so the root must keep them equal) and
    the given (geometry element, xyz, rpy) shapes as both visual and collision."""
    link = ET.SubElement(robot, "link", name=name)
    inertial = ET.SubElement(link, "inertial")
    _origin(inertial, (0, 0, 0))
    ET.SubElement(inertial, "mass", value=f"{mass:g}")
    ET.SubElement(inertial, "inertia", ixx="0.1", ixy="0", ixz="0", iyy="0.1", iyz="0", izz="0.1")
    for geometry, xyz, rpy in shapes:
        for kind in ("visual", "collision"):
            element = ET.SubElement(link, kind)
            _origin(element, xyz, rpy)
            element.append(copy.deepcopy(geometry))
            if kind == "visual":
                material = ET.SubElement(element, "material", name="torso_grey")
                ET.SubElement(material, "color", rgba="0.55 0.57 0.6 1")
    return link


def _geometry(kind: str, **attributes) -> ET.Element:
    geometry = ET.Element("geometry")
    ET.SubElement(geometry, kind, **{k: str(v) for k, v in attributes.items()})
    return geometry


def _prefixed_copy(source: ET.Element, prefix: str, mesh_root: Path) -> list[ET.Element]:
    """Every link and joint of ``source`` with names (and the links and
    mimic joints they refer to) prefixed, and ``package://`` mesh paths made
    absolute so the result loads from anywhere."""
    elements = []
    for element in source:
        if element.tag not in ("link", "joint"):
            continue
        element = copy.deepcopy(element)
        element.set("name", prefix + element.get("name"))
        for ref in element.findall("parent") + element.findall("child"):
            ref.set("link", prefix + ref.get("link"))
        for mimic in element.findall("mimic"):
            mimic.set("joint", prefix + mimic.get("joint"))
        for mesh in element.iter("mesh"):
            filename = mesh.get("filename")
            if filename.startswith("package://"):
                mesh.set("filename", str(mesh_root / filename[len("package://"):]))
        elements.append(element)
    return elements


# -- dual_panda ------------------------------------------------------------

@dataclass(frozen=True)
class Mount:
    """Pose of an arm's panda_link0 in the torso frame (= world frame)."""
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]


# Bump when the assembly below changes: it is part of the cache key.
DUAL_PANDA_VERSION = 1

# Each panda_link0 stands on a shoulder 0.95 m above the floor, 0.2 m either
# side of the middle and behind the table edge (x 0.19), rolled 15 deg outward
# about x. Upright-ish bases keep the whole tool region (x 0.30-0.55,
# |y| < 0.2, z 1.0-1.45) within reach with the hand pointing down, forward,
# sideways or diagonally; the outward roll moves the shoulders (joint 2) apart
# to |y| 0.29 and swings the elbows outward, which helps most when both hands
# work near the middle. (Chosen by an IK + PyBullet collision survey of
# heights 0.9-1.15, |y| 0.12-0.3, roll 0-60 deg, pitch -15-30 deg, yaw +-30;
# see docs/robot_description.md.)
_SHOULDER_ROLL = math.radians(15.0)
DUAL_PANDA_MOUNTS = {
    "right": Mount((0.0, -0.2, 0.95), (_SHOULDER_ROLL, 0.0, 0.0)),
    "left": Mount((0.0, 0.2, 0.95), (-_SHOULDER_ROLL, 0.0, 0.0)),
}


def _rotate_rpy(rpy, v):
    """R(rpy) v with URDF's fixed-axis roll-pitch-yaw (R = Rz Ry Rx)."""
    (cr, sr), (cp, sp), (cy, sy) = ((math.cos(a), math.sin(a)) for a in rpy)
    x, y, z = v
    y, z = cr * y - sr * z, sr * y + cr * z
    x, z = cp * x + sp * z, -sp * x + cp * z
    x, y = cy * x - sy * y, sy * x + cy * y
    return x, y, z


def _torso_shapes(mounts):
    """Column, chest and one shoulder block under each panda_link0, all at
    x < 0.17 so the torso stays clear of the table (x >= 0.19). A shoulder
    block covers link0's footprint (x -0.154..0.072, |y| < 0.095 in link0)."""
    top = min(m.xyz[2] for m in mounts.values()) - 0.12
    half_width = max(abs(m.xyz[1]) for m in mounts.values())
    chest_bottom = top - 0.23
    shapes = [
        (_geometry("cylinder", radius=0.12, length=chest_bottom), (-0.08, 0.0, chest_bottom / 2), (0, 0, 0)),
        (_geometry("box", size=f"0.24 {2 * half_width:.4f} 0.23"), (-0.08, 0.0, top - 0.115), (0, 0, 0)),
    ]
    for m in mounts.values():
        offset = _rotate_rpy(m.rpy, (-0.04, 0.0, -0.06))
        centre = tuple(p + d for p, d in zip(m.xyz, offset))
        shapes.append((_geometry("box", size="0.24 0.2 0.12"), centre, m.rpy))
    return shapes


def _panda_source() -> Path:
    import pybullet_data  # only this builder needs it

    return Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"


def assemble_dual_panda(panda_xml: str, mesh_root: Path, mounts=DUAL_PANDA_MOUNTS) -> str:
    """URDF text: root BASE on the floor, a TORSO, and one prefixed Panda per
    entry of ``mounts`` fixed to the torso."""
    source = ET.fromstring(panda_xml)
    robot = ET.Element("robot", name="dual_panda")
    robot.append(ET.Comment(
        f" Assembled by tetherplan.robot_builders (dual_panda v{DUAL_PANDA_VERSION}) from "
        f"{mesh_root / 'panda.urdf'}; do not edit. "))
    _link(robot, "BASE", 0.0)
    _link(robot, "TORSO", 20.0, _torso_shapes(mounts))
    _fixed_joint(robot, "TORSO_JOINT", "BASE", "TORSO", (0, 0, 0), (0, 0, 0))
    for arm, mount in mounts.items():
        prefix = f"{arm}_"
        robot.extend(_prefixed_copy(source, prefix, mesh_root))
        _fixed_joint(robot, f"{prefix}mount", "TORSO", f"{prefix}panda_link0", mount.xyz, mount.rpy)
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def _build_dual_panda(description_dir: Path) -> Path:
    source = _panda_source()
    panda_xml = source.read_text()
    # Keyed by the assembled text itself (a few milliseconds to build): a
    # changed mount, torso, source file or pybullet_data location (the mesh
    # paths are absolute) can never be served a stale copy.
    text = assemble_dual_panda(panda_xml, source.parent)
    return _cached("dual_panda", text, lambda: text)


_BUILDERS: dict[str, Callable[[Path], Path]] = {
    "dual_panda": _build_dual_panda,
}
