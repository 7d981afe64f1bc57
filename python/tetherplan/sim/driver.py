"""Moving a body with a mass along given poses."""

from __future__ import annotations

import numpy as np

from ..verify.bullet_world import quat

DRIVE_FORCE = 2000.0   # N: enough to carry a tool against the cable


class Driver:
    """Moves a body with a mass along given poses, by a fixed constraint to
    the world whose target is updated every step: the solver gives it the
    velocity of the motion (a body teleported by resetting its pose has
    none, and its contacts and pins then fought the cable in our trials)."""

    def __init__(self, p, client, body, pose):
        self.p, self.client, self.body = p, client, body
        pose = np.asarray(pose, float)
        p.resetBasePositionAndOrientation(body, pose[:3, 3].tolist(), quat(pose[:3, :3]), physicsClientId=client)
        self.constraint = p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                                             pose[:3, 3].tolist(), childFrameOrientation=quat(pose[:3, :3]),
                                             physicsClientId=client)
        self.drive(pose)

    def drive(self, pose) -> None:
        self.p.changeConstraint(self.constraint, jointChildPivot=pose[:3, 3].tolist(),
                                jointChildFrameOrientation=quat(pose[:3, :3]), maxForce=DRIVE_FORCE,
                                physicsClientId=self.client)

    def jump(self, pose) -> None:
        self.p.resetBasePositionAndOrientation(self.body, pose[:3, 3].tolist(), quat(pose[:3, :3]),
                                               physicsClientId=self.client)
        self.p.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)
        self.drive(pose)

    def let_go(self) -> None:
        """No more force: the body is left to gravity and its contacts."""
        self.p.changeConstraint(self.constraint, maxForce=0.0, physicsClientId=self.client)
