"""The slider's bore in the simulation: an eyelet, a closed ring of
frictionless rods around the hole's axis, a body of its own that the cable
touches and nothing else. The cable slides through it and turns in it
freely, and contacts, unlike PyBullet's prismatic constraint between
multibodies (whose sideways drift is never corrected: 25 mm after 2 s of a
5 cm/s motion in our trials), hold it in the hole. A ring, not a tube the
bore's length: a cable bent at the slider wedged its straight segments in a
tube and could no longer slide."""

from __future__ import annotations

import numpy as np

from ..cable.physical import BORE_CLEARANCE, RING_ROD_RADIUS
from ..verify.bullet_world import quat
from .driver import Driver

SIDES = 12
ROD_RADIUS = RING_ROD_RADIUS
RING_MASS = 0.05       # kg, the slider's
CLEARANCE = BORE_CLEARANCE


class Guide:
    def __init__(self, p, client: int, pose: np.ndarray, cable_radius: float):
        """A ring about the z axis of `pose` (4x4, world)."""
        self.p, self.client = p, client
        apothem = cable_radius + CLEARANCE + ROD_RADIUS
        side = 2 * apothem * np.tan(np.pi / SIDES)
        angles = 2 * np.pi * np.arange(SIDES) / SIDES
        # Each side a capsule along the tangent: rotate its z axis onto it.
        orientations = [quat(_side_frame(a)) for a in angles]
        shape = p.createCollisionShapeArray(
            shapeTypes=[p.GEOM_CAPSULE] * SIDES, radii=[ROD_RADIUS] * SIDES, lengths=[side] * SIDES,
            collisionFramePositions=[[apothem * np.cos(a), apothem * np.sin(a), 0.0] for a in angles],
            collisionFrameOrientations=orientations, physicsClientId=client)
        self.body = p.createMultiBody(RING_MASS, shape, physicsClientId=client)
        p.changeDynamics(self.body, -1, lateralFriction=0.0, rollingFriction=0.0, spinningFriction=0.0,
                         physicsClientId=client)
        self.driver = Driver(p, client, self.body, pose)
        self.pose = np.asarray(pose, float)

    def place(self, pose: np.ndarray) -> None:
        """Moved there over the coming step (with the velocity that takes)."""
        self.pose = np.asarray(pose, float)
        self.driver.drive(self.pose)

    def jump(self, pose: np.ndarray) -> None:
        """Put there at once (in or out of use)."""
        self.pose = np.asarray(pose, float)
        self.driver.jump(self.pose)

    @property
    def centre(self) -> np.ndarray:
        return self.pose[:3, 3]

    def park(self, where) -> None:
        """Out of the way (a guide not in use)."""
        frame = np.eye(4)
        frame[:3, 3] = where
        self.jump(frame)


def _side_frame(angle: float) -> np.ndarray:
    tangent = np.array([-np.sin(angle), np.cos(angle), 0.0])
    radial = np.array([np.cos(angle), np.sin(angle), 0.0])
    return np.column_stack([radial, np.cross(tangent, radial), tangent])
