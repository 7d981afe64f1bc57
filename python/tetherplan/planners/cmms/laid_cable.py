"""The cable where it lies while the cable arm leaves it: a fixed obstacle
of capsules that only the moving arm is checked against, so that backing
off from the released slider and going home are planned around it; and
which robot links a cable touches, with room to spare."""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np

from ...geometry.transforms import segment_pose
from ..cell import SLIDER_OBJECT, WorkCell

LAID_CABLE_OBJECT = "laid_cable"
TAIL_TRIM = 0.03       # m from T, as the scene's cable checks (the tool's own tail)
# m of room between the cable left behind and the robot: the simulated
# cable, pulled straight by the balancer, still bends out of the tail over
# a few centimetres and sways when the slider lands on it.
RELEASE_MARGIN = 0.015


def arm_links(robot, arm: str) -> list[str]:
    """The links `arm`'s joints move (its chain, hand and fingers)."""
    still = robot.link_poses()
    lo, hi = robot.limits(arm)
    # Every joint away from home at once: a link moves if any joint before it does.
    moved = robot.link_poses({arm: np.random.default_rng(0).uniform(lo, hi)})
    return [name for name, pose in still.items() if np.abs(moved[name] - pose).max() > 1e-9]


def _capsules(cable: np.ndarray, radius: float, skip) -> tuple[list[dict], list[np.ndarray]]:
    """Capsules along the polyline, leaving out the stretches (from, to) in
    arc length listed in `skip`."""
    shapes, offsets = [], []
    s0 = 0.0
    for a, b in zip(cable[:-1], cable[1:]):
        length = float(np.linalg.norm(b - a))
        if length < 1e-9:
            continue
        pieces = [(s0, s0 + length)]
        for lo, hi in skip:
            pieces = [p for start, end in pieces
                      for p in ((start, min(end, lo)), (max(start, hi), end)) if p[1] - p[0] > 1e-6]
        for start, end in pieces:
            p, q = a + (b - a) * (start - s0) / length, a + (b - a) * (end - s0) / length
            shapes.append({"kind": "capsule", "dims": [radius, float(end - start), 0.0]})
            offsets.append(segment_pose(p, q))
        s0 += length
    return shapes, offsets


def _arc_length_at(cable: np.ndarray, point: np.ndarray) -> float:
    """Arc length along the polyline of its vertex nearest `point`."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(cable, axis=0), axis=1))])
    return float(s[int(np.argmin(np.linalg.norm(cable - point, axis=1)))])


@contextmanager
def cable_as_obstacle(cell: WorkCell, cable: np.ndarray, moving_arm: str, slider_pose: np.ndarray):
    """The scene with `cable` (T -> S -> anchor) as a fixed object that
    only `moving_arm`'s links are checked against. The first TAIL_TRIM at T
    and the stretch inside the slider's bore (the slider's own body covers
    it) are left out."""
    scene, robot = cell.scene, cell.robot
    cable = np.asarray(cable, float)
    extent = float(np.abs(np.asarray(cell.slider.mesh().vertices)[:, 2]).max())   # along the bore (z)
    at_slider = _arc_length_at(cable, slider_pose[:3, 3])
    shapes, offsets = _capsules(cable, cell.cable_radius, [(0.0, TAIL_TRIM), (at_slider - extent, at_slider + extent)])
    scene.add_object(LAID_CABLE_OBJECT, shapes, np.eye(4), offsets=offsets)
    moving = set(arm_links(robot, moving_arm))
    allowed = [n for n in scene.objects if n != LAID_CABLE_OBJECT] + [n for n in robot.link_names if n not in moving]
    for name in allowed:
        scene.allow_collision(LAID_CABLE_OBJECT, name)
    try:
        yield scene
    finally:
        for name in allowed:
            scene.disallow_collision(LAID_CABLE_OBJECT, name)
        scene.remove(LAID_CABLE_OBJECT)


def robot_links_touched(cell: WorkCell, q: dict, cable: np.ndarray, margin: float = 0.0) -> list[str]:
    """Robot links the cable comes within `margin` of in state q (the scene
    as the caller set it up: the tool held, the slider placed); the slider
    the cable runs through is no contact."""
    scene = cell.scene
    links = set(cell.robot.link_names)
    scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT], robot_margin=margin)
    try:
        pairs = scene.state_collisions(q, cable)
    finally:
        scene.set_cable(radius=cell.cable_radius)
    return sorted({name for pair in pairs if "cable" in pair for name in pair if name in links})
