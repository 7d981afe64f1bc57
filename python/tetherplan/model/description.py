"""Robot description files: which chains of a URDF are the arms, which joints
are held fixed, planning limits, the gripper, the home configuration.

A description is YAML beside (or pointing at) its URDF; see
docs/robot_description.md for the keys. Every problem is a TaskError that
names the file and the key path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from ..errors import TaskError
from .builders import build_urdf

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"


@dataclass(frozen=True)
class GripperSpec:
    joints: tuple[str, ...]
    finger_links: tuple[str, ...]
    body_links: tuple[str, ...]
    stroke: float
    tcp_from_flange: float
    finger_size: tuple[float, float, float]


@dataclass(frozen=True)
class ArmSpec:
    name: str
    base_link: str
    tcp_link: str
    joints: tuple[str, ...]
    home: tuple[float, ...]
    gripper: GripperSpec | None
    # rad/s^2 per joint (in `joints` order): what a time-parameterised
    # trajectory may ask of each joint (a URDF has velocity limits only).
    acceleration_limits: tuple[float, ...] | None = None


@dataclass(frozen=True)
class RobotDescription:
    path: Path
    name: str
    urdf_path: Path
    arms: dict[str, ArmSpec]
    fixed_joints: dict[str, float]
    planning_limit_margin: float
    extra: dict = field(default_factory=dict)


class _Reader:
    """Walks a parsed YAML mapping and reports problems with their key path."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, key: str, message: str):
        raise TaskError(f"{self.path}: {key}: {message}")

    def mapping(self, value, key: str) -> dict:
        if not isinstance(value, dict):
            self.fail(key, f"expected a mapping, got {type(value).__name__} {value!r}")
        return value

    def require(self, mapping: dict, name: str, key: str):
        if name not in mapping:
            self.fail(f"{key}.{name}" if key else name, "missing required key")
        return mapping[name]

    def string(self, value, key: str) -> str:
        if not isinstance(value, str) or not value:
            self.fail(key, f"expected a non-empty string, got {value!r}")
        return value

    def number(self, value, key: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"expected a finite number, got {value!r}")
        try:
            finite = math.isfinite(value)
        except OverflowError:  # an integer too large for a float
            finite = False
        if not finite:
            self.fail(key, f"expected a finite number, got {value!r}")
        return float(value)

    def numbers(self, value, key: str, count: int | None = None) -> tuple[float, ...]:
        if not isinstance(value, (list, tuple)):
            self.fail(key, f"expected a list of numbers, got {value!r}")
        if count is not None and len(value) != count:
            self.fail(key, f"expected {count} numbers, got {len(value)}")
        return tuple(self.number(v, f"{key}[{i}]") for i, v in enumerate(value))

    def strings(self, value, key: str) -> tuple[str, ...]:
        if not isinstance(value, (list, tuple)) or not value:
            self.fail(key, f"expected a non-empty list of names, got {value!r}")
        return tuple(self.string(v, f"{key}[{i}]") for i, v in enumerate(value))


def resolve_description_path(name_or_path: str | Path) -> Path:
    """A built-in robot name (a folder of models/) or a path to a YAML file."""
    candidate = Path(name_or_path)
    if candidate.suffix in (".yaml", ".yml") or candidate.exists():
        if not candidate.is_file():
            raise TaskError(f"{candidate}: robot description file not found")
        return candidate.resolve()
    builtin = MODELS_DIR / str(name_or_path) / f"{name_or_path}.yaml"
    if builtin.is_file():
        return builtin
    known = sorted(p.name for p in MODELS_DIR.iterdir() if (p / f"{p.name}.yaml").is_file())
    raise TaskError(
        f"unknown robot {str(name_or_path)!r}: not a built-in robot ({', '.join(known)}) "
        "and not a path to a robot description file"
    )


def _gripper(r: _Reader, value, key: str) -> GripperSpec:
    g = r.mapping(value, key)
    return GripperSpec(
        joints=r.strings(r.require(g, "joints", key), f"{key}.joints"),
        finger_links=r.strings(r.require(g, "finger_links", key), f"{key}.finger_links"),
        body_links=r.strings(r.require(g, "body_links", key), f"{key}.body_links"),
        stroke=r.number(r.require(g, "stroke", key), f"{key}.stroke"),
        tcp_from_flange=r.number(r.require(g, "tcp_from_flange", key), f"{key}.tcp_from_flange"),
        finger_size=r.numbers(r.require(g, "finger_size", key), f"{key}.finger_size", 3),
    )


def _accelerations(r: _Reader, value, key: str, count: int) -> tuple[float, ...]:
    """One positive number for every joint of the arm, or a list of them."""
    values = (r.number(value, key),) * count if isinstance(value, (int, float)) else r.numbers(value, key, count)
    if any(v <= 0.0 for v in values):
        r.fail(key, f"expected accelerations > 0 (rad/s^2), got {list(values)}")
    return values


def load_description(path: Path) -> RobotDescription:
    r = _Reader(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise TaskError(f"{path}: not valid YAML: {exc}") from exc
    except UnicodeDecodeError as exc:
        raise TaskError(f"{path}: not a text (UTF-8) file") from exc
    except OSError as exc:
        raise TaskError(f"{path}: cannot read: {exc.strerror}") from exc
    doc = r.mapping(raw, "(top level)")
    name = r.string(r.require(doc, "name", ""), "name")
    if "urdf_builder" in doc:
        # Robots assembled from files another package ships (e.g. two Panda
        # arms from pybullet_data): the URDF is written to a cache at load time.

        builder = r.string(doc["urdf_builder"], "urdf_builder")
        try:
            urdf_path = build_urdf(builder, path.parent)
        except (KeyError, ImportError, OSError) as exc:
            r.fail("urdf_builder", f"cannot assemble the URDF with builder {builder!r}: {exc}")
    else:
        urdf_path = (path.parent / r.string(r.require(doc, "urdf", ""), "urdf")).resolve()
    if not urdf_path.is_file():
        r.fail("urdf", f"URDF file {urdf_path} does not exist or is not a file")

    grippers = r.mapping(doc.get("gripper", {}), "gripper")
    homes = r.mapping(r.require(doc, "home", ""), "home")
    accelerations = r.mapping(doc.get("acceleration_limits", {}) or {}, "acceleration_limits")
    arms_raw = r.mapping(r.require(doc, "arms", ""), "arms")
    if not arms_raw:
        r.fail("arms", "expected at least one arm")
    arms: dict[str, ArmSpec] = {}
    for arm_name, spec in arms_raw.items():
        key = f"arms.{arm_name}"
        if not isinstance(arm_name, str):
            r.fail(key, f"arm names must be strings, got {type(arm_name).__name__} {arm_name!r}")
        spec = r.mapping(spec, key)
        joints = r.strings(r.require(spec, "joints", key), f"{key}.joints")
        if arm_name not in homes:
            r.fail(f"home.{arm_name}", "missing home configuration for this arm")
        arms[arm_name] = ArmSpec(
            name=arm_name,
            base_link=r.string(r.require(spec, "base_link", key), f"{key}.base_link"),
            tcp_link=r.string(r.require(spec, "tcp_link", key), f"{key}.tcp_link"),
            joints=joints,
            home=r.numbers(homes[arm_name], f"home.{arm_name}", len(joints)),
            gripper=_gripper(r, grippers[arm_name], f"gripper.{arm_name}") if arm_name in grippers else None,
            acceleration_limits=(_accelerations(r, accelerations[arm_name], f"acceleration_limits.{arm_name}",
                                                len(joints)) if arm_name in accelerations else None),
        )
    for arm_name in accelerations:
        if arm_name not in arms:
            r.fail(f"acceleration_limits.{arm_name}", f"no arm of this name (arms: {list(arms)})")
    fixed_raw = r.mapping(doc.get("fixed_joints", {}) or {}, "fixed_joints")
    fixed = {str(k): r.number(v, f"fixed_joints.{k}") for k, v in fixed_raw.items()}
    margin = r.number(doc.get("planning_limit_margin", 0.0), "planning_limit_margin")
    if margin < 0.0:
        r.fail("planning_limit_margin", f"expected a value >= 0, got {margin}")
    known = {"name", "urdf", "urdf_builder", "arms", "fixed_joints", "planning_limit_margin", "gripper", "home",
             "acceleration_limits"}
    extra = {k: v for k, v in doc.items() if k not in known}
    return RobotDescription(path, name, urdf_path, arms, fixed, margin, extra)
