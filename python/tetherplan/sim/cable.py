"""The simulated cable: a chain of short capsule segments joined by
spherical joints, laid out along a starting polyline. An articulated chain
cannot stretch (separate bodies joined by point-to-point constraints drift
apart under a balancer's pull: 40 mm gaps at 10 N in our trials), but a
long one is unstable, so the cable is a few short chains ("pieces") joined
end to end by point-to-point constraints. Its ends
can be pinned to a body point (T on the tool) or to a point in the world (a
fixed end). Segments are numbered from T across the pieces."""

from __future__ import annotations

import numpy as np

from ..cable.physical import CABLE_FRICTION, LINEAR_DENSITY, LINK_LENGTH
from ..geometry.transforms import frame_along
from ..verify.bullet_world import quat

# A real cable's internal friction stops it swinging within a second or so.
# Here a zero-velocity motor of bounded torque at every joint: the solver
# treats it implicitly, so it stays stable where PyBullet's explicit joint
# and body damping made the light chain blow up in our trials. 1e-3 N m
# settles a 0.9 m chain below 2 mm/s in 4 s.
JOINT_FRICTION = 1e-3     # N m
# The segments' own inertia about their axis (~2e-8 kg m^2) is too small for
# a 1/240 s step; a floor on it changes the cable's resting shape not at all.
INERTIA_FLOOR = 1e-6      # kg m^2
PIN_FORCE = 500.0         # N, the constraints holding the cable's ends and joining its pieces
# A long articulated chain pinned at both ends blew up in PyBullet in our
# trials (20 segments and more, depending on the shape); ten held in every
# case, and PyBullet passes at most 128 joint velocities per body anyway.
PIECE_SEGMENTS = 10


def _resample(polyline: np.ndarray, link_length: float) -> np.ndarray:
    """Points along the polyline, evenly spaced by arc length, about
    link_length apart, both ends kept."""
    polyline = np.asarray(polyline, float)
    lengths = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(lengths)])
    count = max(1, int(np.ceil(s[-1] / link_length - 1e-9)))
    t = np.linspace(0.0, s[-1], count + 1)
    return np.array([np.interp(t, s, polyline[:, k]) for k in range(3)]).T


def _frame(position, orientation, p) -> np.ndarray:
    frame = np.eye(4)
    frame[:3, :3] = np.asarray(p.getMatrixFromQuaternion(orientation)).reshape(3, 3)
    frame[:3, 3] = position
    return frame


class SimCable:
    def __init__(self, p, client: int, polyline, radius: float = 0.004, link_length: float = LINK_LENGTH,
                 linear_density: float = LINEAR_DENSITY, colour=None, first_mass: float | None = None):
        """`first_mass`: a heavier first segment (a strain relief where the
        cable leaves the tool), which the solver needs to hold the cable's
        pull at T against a tool hundreds of times heavier than a segment."""
        if radius <= 0 or link_length <= 2 * radius:
            raise ValueError(f"cable: link_length ({link_length}) must exceed the cable's diameter ({2 * radius})")
        self.p, self.client, self.radius, self.density = p, client, radius, linear_density
        points = _resample(polyline, link_length)
        lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
        self.half = (lengths / 2).tolist()
        self.masses = (linear_density * lengths).tolist()
        if first_mass is not None:
            self.masses[0] = max(self.masses[0], float(first_mass))
        self.count = len(lengths)
        self.pieces, self.where = [], []
        # Per piece, each joint's rest turn (the layout's bend there): the
        # joint position that undoes it lays the two segments straight.
        self.straight = {}
        for first in range(0, self.count, PIECE_SEGMENTS):
            last = min(first + PIECE_SEGMENTS, self.count)
            body = self._piece(points[first:last + 1], lengths[first:last], np.asarray(self.masses[first:last]),
                               radius, colour)
            self.pieces.append(body)
            for k in range(first, last):
                self.where.append((body, k - first - 1))
            if first > 0:
                # The previous piece's end held to this piece's start.
                before = self.where[first - 1]
                joint = p.createConstraint(before[0], before[1], body, -1, p.JOINT_POINT2POINT, [0, 0, 0],
                                           self._end_in_com(first - 1), [0, 0, -self.half[first]],
                                           physicsClientId=client)
                p.changeConstraint(joint, maxForce=PIN_FORCE, physicsClientId=client)
                p.setCollisionFilterPair(before[0], body, before[1], -1, 0, physicsClientId=client)

    def _piece(self, points, lengths, mass, radius, colour):
        p, client = self.p, self.client
        rotations = [frame_along(a, b - a)[:3, :3] for a, b in zip(points[:-1], points[1:])]
        half = lengths / 2

        def shape(k, centre_offset):
            # PyBullet places a link's shapes in its joint frame, here the
            # segment's start, and the base's in its centre.
            height = max(lengths[k] - 2 * radius, 1e-4)
            collision = p.createCollisionShape(p.GEOM_CAPSULE, radius=radius, height=height,
                                               collisionFramePosition=[0, 0, centre_offset], physicsClientId=client)
            visual = -1
            if colour is not None:
                visual = p.createVisualShape(p.GEOM_CAPSULE, radius=radius, length=height, rgbaColor=list(colour),
                                             visualFramePosition=[0, 0, centre_offset], physicsClientId=client)
            return collision, visual

        count = len(lengths)
        base_collision, base_visual = shape(0, 0.0)
        links = [shape(k, half[k]) for k in range(1, count)]
        n = count - 1
        body = p.createMultiBody(
            float(mass[0]), base_collision, base_visual, basePosition=((points[0] + points[1]) / 2).tolist(),
            baseOrientation=quat(rotations[0]),
            linkMasses=mass[1:].tolist(), linkCollisionShapeIndices=[c for c, _ in links],
            linkVisualShapeIndices=[v for _, v in links],
            # A joint sits at the end of the previous segment: from the
            # base's centre for the first, from the previous start after.
            linkPositions=([[0, 0, float(half[0])]] + [[0, 0, float(lengths[k])] for k in range(1, n)])[:n],
            linkOrientations=[quat(rotations[k].T @ rotations[k + 1]) for k in range(n)],
            linkInertialFramePositions=[[0, 0, float(half[k])] for k in range(1, count)],
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
            linkParentIndices=list(range(n)), linkJointTypes=[p.JOINT_SPHERICAL] * n,
            linkJointAxis=[[0, 0, 1]] * n, physicsClientId=client)
        if n:
            # Spherical joints come with a holding motor: the cable is limp.
            p.setJointMotorControlMultiDofArray(body, list(range(n)), p.POSITION_CONTROL,
                                                targetPositions=[[0, 0, 0, 1]] * n, positionGains=[0.0] * n,
                                                velocityGains=[1.0] * n, forces=[[JOINT_FRICTION] * 3] * n,
                                                physicsClientId=client)
        self.straight[body] = [list(quat(rotations[k + 1].T @ rotations[k])) for k in range(n)]
        for link in range(-1, n):
            inertia = np.maximum(p.getDynamicsInfo(body, link, physicsClientId=client)[2], INERTIA_FLOOR)
            p.changeDynamics(body, link, localInertiaDiagonal=inertia.tolist(), lateralFriction=CABLE_FRICTION,
                             physicsClientId=client)
        return body

    def straighten_after(self, segment: int) -> None:
        """Every segment after `segment` laid straight on along its axis
        (what a balancer holds inside, drawn taut into the drum, not a
        tangle that would come out whole when paid out): the rest of its
        piece at rest relative to it, later pieces given its linear velocity
        only (laid anew every step, they carry no motion of their own)."""
        p, c = self.p, self.client
        body, link = self.where[segment]
        frame = self.segment_frame(segment)
        axis, orientation = frame[:3, 2], quat(frame[:3, :3])
        start = frame[:3, 3] - self.half[segment] * axis
        first = segment - segment % PIECE_SEGMENTS
        joints = list(range(segment - first, len(self.straight[body])))
        if joints:
            p.resetJointStatesMultiDof(body, joints, targetValues=[self.straight[body][j] for j in joints],
                                       targetVelocities=[[0.0, 0.0, 0.0]] * len(joints), physicsClientId=c)
        velocity = p.getLinkState(body, link, computeLinkVelocity=1, physicsClientId=c)[6] if link >= 0 else \
            p.getBaseVelocity(body, physicsClientId=c)[0]
        run = sum(2 * h for h in self.half[segment:first + PIECE_SEGMENTS])
        for k0 in range(first + PIECE_SEGMENTS, self.count, PIECE_SEGMENTS):
            piece = self.pieces[k0 // PIECE_SEGMENTS]
            centre = start + (run + self.half[k0]) * axis
            p.resetBasePositionAndOrientation(piece, centre.tolist(), orientation, physicsClientId=c)
            p.resetBaseVelocity(piece, list(velocity), [0.0, 0.0, 0.0], physicsClientId=c)
            turns = self.straight[piece]
            if turns:
                p.resetJointStatesMultiDof(piece, list(range(len(turns))), targetValues=turns,
                                           targetVelocities=[[0.0, 0.0, 0.0]] * len(turns), physicsClientId=c)
            run += sum(2 * h for h in self.half[k0:k0 + PIECE_SEGMENTS])

    def body_link(self, segment: int) -> tuple[int, int]:
        """(PyBullet body, link index) of a segment; link -1 is a piece's base."""
        return self.where[segment]

    def segment_frame(self, segment: int) -> np.ndarray:
        """World frame at the segment's centre, z along the cable (the
        frame constraints on it are expressed in)."""
        body, link = self.where[segment]
        if link == -1:
            pos, orn = self.p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        else:
            state = self.p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=self.client)
            pos, orn = state[0], state[1]
        return _frame(pos, orn, self.p)

    def _end_in_com(self, segment):
        return [0.0, 0.0, self.half[segment]]

    def _pin(self, parent, parent_link, parent_point, child, child_link, child_point):
        c = self.p.createConstraint(parent, parent_link, child, child_link, self.p.JOINT_POINT2POINT, [0, 0, 0],
                                    list(map(float, parent_point)), list(map(float, child_point)),
                                    physicsClientId=self.client)
        self.p.changeConstraint(c, maxForce=PIN_FORCE, physicsClientId=self.client)
        return c

    def pin_start(self, body: int, point_in_body) -> int:
        """The cable's start held at a point of `body` (e.g. T on the tool)."""
        return self._pin(body, -1, point_in_body, self.pieces[0], -1, [0, 0, -self.half[0]])

    def pin_start_to_world(self, point) -> int:
        return self._pin(self.pieces[0], -1, [0, 0, -self.half[0]], -1, -1, point)

    def pin_end_to_world(self, point) -> int:
        """The cable's end held at a point in the world (a fixed end F)."""
        body, link = self.where[-1]
        return self._pin(body, link, self._end_in_com(self.count - 1), -1, -1, point)

    def set_collision_group(self, group: int, mask: int) -> None:
        for body, link in self.where:
            self.p.setCollisionFilterGroupMask(body, link, group, mask, physicsClientId=self.client)

    def ignore_contacts_with(self, body: int, segments=None) -> None:
        """No contacts between `body` and these segments (all by default)."""
        for k in range(self.count) if segments is None else segments:
            mine, link = self.where[k]
            self.p.setCollisionFilterPair(mine, body, link, -1, 0, physicsClientId=self.client)

    def _frames(self):
        """Every segment's (start, unit direction) in the world now."""
        p, c = self.p, self.client
        starts, axes = [], []
        for k0, body in zip(range(0, self.count, PIECE_SEGMENTS), self.pieces):
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=c)
            base = _frame(pos, orn, p)
            starts.append(base[:3, 3] - self.half[k0] * base[:3, 2])
            axes.append(base[:3, 2])
            n = min(PIECE_SEGMENTS, self.count - k0) - 1
            if n:
                for st in p.getLinkStates(body, list(range(n)), computeForwardKinematics=True, physicsClientId=c):
                    frame = _frame(st[4], st[5], p)
                    starts.append(frame[:3, 3])
                    axes.append(frame[:3, 2])
        return np.array(starts), np.array(axes)

    def points(self) -> np.ndarray:
        """(segments + 1, 3): the cable's joint points in the world now, from its start."""
        starts, axes = self._frames()
        return np.vstack([starts, starts[-1] + 2 * self.half[-1] * axes[-1]])

    def segment_at(self, point) -> int:
        """The segment whose centre is nearest to a point."""
        points = self.points()
        return int(np.argmin(np.linalg.norm((points[:-1] + points[1:]) / 2 - np.asarray(point), axis=1)))

    @staticmethod
    def speed(before: np.ndarray, after: np.ndarray, seconds: float) -> float:
        """Largest mean speed of any joint point between two `points()`
        readings (m/s): a simulation that blows up shows here first.
        (Measured from positions: PyBullet's base velocity of a pinned
        chain reads wrong.)"""
        return float(np.linalg.norm(after - before, axis=1).max() / seconds)
