"""A hole the simulated cable slides through: the slider's bore, or the
balancer's outlet at B. Modelled as a short tube of frictionless rods around
the hole's axis, a body of its own that the cable touches and nothing else:
the cable slides along it and turns in it freely, and contacts, unlike
PyBullet's prismatic constraint between multibodies (whose sideways drift
is never corrected: 25 mm after 2 s of a 5 cm/s motion in our trials),
hold it in the hole."""

from __future__ import annotations

import numpy as np

from ..bullet_world import quat

RODS = 8
ROD_RADIUS = 0.003
CLEARANCE = 0.0005     # m between the cable and the rods


class Guide:
    def __init__(self, p, client: int, pose: np.ndarray, length: float, cable_radius: float):
        """A tube of `length` along the z axis of `pose` (4x4, world)."""
        self.p, self.client, self.length = p, client, float(length)
        ring = cable_radius + CLEARANCE + ROD_RADIUS
        angles = 2 * np.pi * np.arange(RODS) / RODS
        shape = p.createCollisionShapeArray(
            shapeTypes=[p.GEOM_CAPSULE] * RODS, radii=[ROD_RADIUS] * RODS,
            lengths=[max(self.length - 2 * ROD_RADIUS, 1e-4)] * RODS,
            collisionFramePositions=[[ring * np.cos(a), ring * np.sin(a), 0.0] for a in angles],
            collisionFrameOrientations=[[0, 0, 0, 1]] * RODS, physicsClientId=client)
        self.body = p.createMultiBody(0, shape, physicsClientId=client)
        p.changeDynamics(self.body, -1, lateralFriction=0.0, rollingFriction=0.0, spinningFriction=0.0,
                         physicsClientId=client)
        self.place(pose)

    def place(self, pose: np.ndarray) -> None:
        self.pose = np.asarray(pose, float)
        self.p.resetBasePositionAndOrientation(self.body, self.pose[:3, 3].tolist(), quat(self.pose[:3, :3]),
                                               physicsClientId=self.client)

    @property
    def centre(self) -> np.ndarray:
        return self.pose[:3, 3]

    def park(self, where) -> None:
        """Out of the way (a guide not in use)."""
        frame = np.eye(4)
        frame[:3, 3] = where
        self.place(frame)
