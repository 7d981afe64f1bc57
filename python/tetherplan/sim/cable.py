"""The simulated cable: a chain of small capsule links joined end to end by
point-to-point constraints, laid out along a starting polyline. Its ends can
be pinned to a body (the tool's tail point) or to a point in the world (a
fixed end). Neighbouring links do not collide with each other; everything
else (robot, table, obstacles) does."""

from __future__ import annotations

import numpy as np

from ..bullet_world import quat

LINK_LENGTH = 0.02        # m, target length of one link
LINEAR_DENSITY = 0.08     # kg/m: a light power cable
CONSTRAINT_FORCE = 50.0   # N, the joints' strength: stiff enough to hold, soft enough to stay stable
# A real cable's internal friction stops it swinging within a second or so;
# PyBullet's velocity damping stands in for it (0.2 left a 0.9 m chain
# swinging at 0.1 m/s after 8 s, 1.0 settles it below 0.03 m/s in 4 s).
DAMPING = 1.0


def _resample(polyline: np.ndarray, link_length: float) -> np.ndarray:
    """Points along the polyline, evenly spaced by arc length, about
    link_length apart, both ends kept."""
    polyline = np.asarray(polyline, float)
    lengths = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(lengths)])
    count = max(1, int(np.ceil(s[-1] / link_length - 1e-9)))
    t = np.linspace(0.0, s[-1], count + 1)
    return np.array([np.interp(t, s, polyline[:, k]) for k in range(3)]).T


class SimCable:
    def __init__(self, p, client: int, polyline, radius: float = 0.004, link_length: float = LINK_LENGTH,
                 linear_density: float = LINEAR_DENSITY):
        if radius <= 0 or link_length <= 2 * radius:
            raise ValueError(f"cable: link_length ({link_length}) must exceed the cable's diameter ({2 * radius})")
        self.p, self.client, self.radius = p, client, radius
        points = _resample(polyline, link_length)
        self.links, self.half = [], []
        for a, b in zip(points[:-1], points[1:]):
            d = b - a
            length = float(np.linalg.norm(d))
            z = d / length
            helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
            x = np.cross(helper, z)
            x /= np.linalg.norm(x)
            rotation = np.column_stack([x, np.cross(z, x), z])
            # PyBullet's capsule height excludes the two caps.
            shape = p.createCollisionShape(p.GEOM_CAPSULE, radius=radius, height=max(length - 2 * radius, 1e-4),
                                           physicsClientId=client)
            body = p.createMultiBody(linear_density * length, shape, basePosition=((a + b) / 2).tolist(),
                                     baseOrientation=quat(rotation), physicsClientId=client)
            p.changeDynamics(body, -1, linearDamping=DAMPING, angularDamping=DAMPING, lateralFriction=0.5,
                             physicsClientId=client)
            self.links.append(body)
            self.half.append(length / 2)
        for k in range(len(self.links) - 1):
            c = p.createConstraint(self.links[k], -1, self.links[k + 1], -1, p.JOINT_POINT2POINT, [0, 0, 0],
                                   [0, 0, self.half[k]], [0, 0, -self.half[k + 1]], physicsClientId=client)
            p.changeConstraint(c, maxForce=CONSTRAINT_FORCE, physicsClientId=client)
            p.setCollisionFilterPair(self.links[k], self.links[k + 1], -1, -1, 0, physicsClientId=client)

    def pin_start(self, body: int, point_in_body) -> int:
        """The first link's start held at a point of `body` (e.g. T on the tool)."""
        return self.p.createConstraint(body, -1, self.links[0], -1, self.p.JOINT_POINT2POINT, [0, 0, 0],
                                       list(map(float, point_in_body)), [0, 0, -self.half[0]],
                                       physicsClientId=self.client)

    def pin_end_to_world(self, point) -> int:
        """The last link's end held at a point in the world (a fixed end F)."""
        return self.p.createConstraint(self.links[-1], -1, -1, -1, self.p.JOINT_POINT2POINT, [0, 0, 0],
                                       [0, 0, self.half[-1]], list(map(float, point)), physicsClientId=self.client)

    def pin_start_to_world(self, point) -> int:
        return self.p.createConstraint(self.links[0], -1, -1, -1, self.p.JOINT_POINT2POINT, [0, 0, 0],
                                       [0, 0, -self.half[0]], list(map(float, point)), physicsClientId=self.client)

    def ignore_contacts_with(self, body: int) -> None:
        """No contacts between the cable and `body` (e.g.
        the body the cable leaves from)."""
        for link in self.links:
            self.p.setCollisionFilterPair(link, body, -1, -1, 0, physicsClientId=self.client)

    def points(self) -> np.ndarray:
        """(links + 1, 3) the cable's joint points in the world now."""
        out = []
        for link, half in zip(self.links, self.half):
            pos, orn = self.p.getBasePositionAndOrientation(link, physicsClientId=self.client)
            z = np.asarray(self.p.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 2]
            out.append(np.asarray(pos) - half * z)
        pos, orn = self.p.getBasePositionAndOrientation(self.links[-1], physicsClientId=self.client)
        z = np.asarray(self.p.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 2]
        out.append(np.asarray(pos) + self.half[-1] * z)
        return np.array(out)

    def max_speed(self) -> float:
        """Largest linear speed of any link (m/s): a simulation that blows up shows here first."""
        return max(float(np.linalg.norm(self.p.getBaseVelocity(link, physicsClientId=self.client)[0]))
                   for link in self.links)
