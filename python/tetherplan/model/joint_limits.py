"""How fast each arm joint may move: velocity limits from the URDF's
`<limit velocity=...>`, acceleration limits from the robot description's
`acceleration_limits` (a URDF has none). Used to time-parameterise a plan."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import TaskError
from .description import RobotDescription


@dataclass(frozen=True)
class MotionLimits:
    """Per joint, in the order of `joint_names`: velocity (rad/s) and
    acceleration (rad/s^2) limits."""
    joint_names: tuple[str, ...]
    velocity: np.ndarray
    acceleration: np.ndarray


def urdf_velocity_limits(urdf_path, joint_names) -> np.ndarray:
    """The URDF's velocity limit of each named joint; a TaskError names the
    joints that have none (or a non-positive one)."""
    path = Path(urdf_path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise TaskError(f"{path}: cannot read the URDF: {exc}") from exc
    found = {}
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if limit is not None and limit.get("velocity") is not None:
            try:
                found[joint.get("name")] = float(limit.get("velocity"))
            except ValueError:
                pass
    missing = [n for n in joint_names if not found.get(n, 0.0) > 0.0]
    if missing:
        raise TaskError(f"{path}: no positive <limit velocity=...> for joint(s) {', '.join(missing)}: "
                        "a trajectory needs every arm joint's velocity limit")
    return np.array([found[n] for n in joint_names], dtype=float)


def motion_limits(description: RobotDescription, arms, urdf_path=None) -> MotionLimits:
    """Limits of the joints of `arms` (in that order, each arm's joints in
    order): velocities from the URDF (`urdf_path`, by default the
    description's), accelerations from the description."""
    names, accelerations = [], []
    for arm in arms:
        spec = description.arms.get(arm)
        if spec is None:
            raise TaskError(f"{description.path}: no arm {arm!r} (arms: {list(description.arms)})")
        if spec.acceleration_limits is None:
            raise TaskError(f"{description.path}: acceleration_limits.{arm}: missing; a trajectory needs the "
                            "joints' acceleration limits (rad/s^2)")
        names += spec.joints
        accelerations += spec.acceleration_limits
    velocity = urdf_velocity_limits(urdf_path or description.urdf_path, names)
    return MotionLimits(tuple(names), velocity, np.array(accelerations, dtype=float))
