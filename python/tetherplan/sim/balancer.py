"""The tool balancer in the simulation: it holds the cable at B and pays it
out or draws it in so that the pull on it is its constant tension.

The cable is pinned at B by a point-to-point constraint whose force is
capped at the tension (along the cable): pulled harder, the cable slips out through the pin;
after every step the pin is made anew at the cable's point now nearest to
B, moved a little towards T (the drum winding in), which the capped pin then
draws up with at most the tension. The cable beyond the pin is inside the
balancer: weightless, touching nothing, and laid straight on from the pin
after every step, so that the point nearest B is further along it when
the cable is pulled (stored cable left to float, folded back at B, held
the pin where it was while the cable was dragged 0.35 m from B). (A chain pulled up through a guide
by a force at its far end, the direct model, whipped about until the
simulation blew up; a pin moved at a rate proportional to the pull was
unstable against a taut cable.)"""

from __future__ import annotations

import numpy as np

from .cable import SimCable

# m/s: how fast the drum takes up slack. A spring drum takes it up as fast
# as it is given; the model needs a bound, one above what plans ask (up to
# 0.3 m/s over the six paper benchmarks: at 0.1 m/s their cable went slack).
WIND_IN_SPEED = 0.5
SLACK = 0.9            # a pull below this fraction of the tension is slack to take up
REPIN = 1e-3           # m: the pin is made anew only when the cable has moved this far (keeps the solver warm)
class Balancer:
    def __init__(self, cable: SimCable, anchor, tension: float, time_step: float, out: float,
                 inside_group: tuple[int, int] = (0, 0), outside_group: tuple[int, int] = (1, 0)):
        """`out`: the length of cable out of the balancer now (from T).
        Segments inside get collision `inside_group` (group, mask), those
        out `outside_group`."""
        self.cable, self.p, self.client = cable, cable.p, cable.client
        self.anchor = np.asarray(anchor, float)
        self.tension, self.time_step = float(tension), float(time_step)
        self.starts = np.concatenate([[0.0], np.cumsum(2 * np.asarray(cable.half))])
        self.groups = {True: inside_group, False: outside_group}
        self.inside = [None] * cable.count
        self.constraint, self.segment, self.pull = None, None, 0.0
        self.out = float(out)
        self.ran_out = False
        self._pin()
        self._sort_segments()

    def _pin(self):
        """The pin at the point `out` along the cable. PyBullet cannot move a
        constraint's pivot on its parent body, so the pin is made anew."""
        k = int(np.clip(np.searchsorted(self.starts, self.out, side="right") - 1, 0, self.cable.count - 1))
        along = self.out - self.starts[k] - self.cable.half[k]
        if self.constraint is not None:
            self.p.removeConstraint(self.constraint, physicsClientId=self.client)
        body, link = self.cable.body_link(k)
        self.constraint = self.p.createConstraint(body, link, -1, -1, self.p.JOINT_POINT2POINT, [0, 0, 0],
                                                  [0.0, 0.0, along], self.anchor.tolist(), physicsClientId=self.client)
        self.segment, self.along = k, along
        self._cap()

    def _cap(self):
        """PyBullet caps a constraint's force on each world axis, not in
        magnitude: capped at the tension, a diagonal cable was pulled with up
        to 1.7 times it (15.7 N on benchmark 1). Capped at the tension's
        largest component along the cable at the pin, the pull is the
        tension (9.9 N median, 10.6 N at most there); sideways to a diagonal
        cable the pin holds with less, which a taut cable does not ask."""
        axis = self.cable.segment_frame(self.segment)[:3, 2]
        self.p.changeConstraint(self.constraint, maxForce=self.tension * float(np.abs(axis).max()),
                                physicsClientId=self.client)

    def gap(self) -> float:
        """How far the cable's point held at the outlet is from B (m): a
        pin that cannot hold the cable there shows here."""
        frame = self.cable.segment_frame(self.segment)
        return float(np.linalg.norm(frame[:3, 3] + self.along * frame[:3, 2] - self.anchor))

    def _nearest_point(self) -> float:
        """Where along the cable (m from T) its point nearest to B is, searched about the pinned segment."""
        best, where = np.inf, self.out
        for k in range(max(0, self.segment - 3), min(self.cable.count, self.segment + 4)):
            frame = self.cable.segment_frame(k)
            half = self.cable.half[k]
            t = float(np.clip(frame[:3, 2] @ (self.anchor - frame[:3, 3]), -half, half))
            gap = np.linalg.norm(frame[:3, 3] + t * frame[:3, 2] - self.anchor)
            if gap < best:
                best, where = gap, self.starts[k] + half + t
        return where

    def _sort_segments(self):
        for k in range(self.cable.count):
            inside = self.starts[k] >= self.out
            if inside != self.inside[k]:
                body, link = self.cable.body_link(k)
                group, mask = self.groups[inside]
                self.p.setCollisionFilterGroupMask(body, link, group, mask, physicsClientId=self.client)
                self.inside[k] = inside

    def before_step(self):
        """Forces for the coming step: what is inside the balancer weighs nothing."""
        for k in range(self.segment + 1, self.cable.count):
            body, link = self.cable.body_link(k)
            self.p.applyExternalForce(body, link, [0.0, 0.0, 9.81 * self.cable.masses[k]],
                                      self.cable.segment_frame(k)[:3, 3].tolist(), self.p.WORLD_FRAME,
                                      physicsClientId=self.client)

    def after_step(self):
        """Wind in while the cable is slack; follow it where it has slipped
        out; the stored cable laid straight on from the pin again."""
        self.pull = float(np.linalg.norm(self.p.getConstraintState(self.constraint, physicsClientId=self.client)[:3]))
        nearest = self._nearest_point()
        out = None
        if self.pull < SLACK * self.tension:
            out = min(nearest, self.out) - WIND_IN_SPEED * self.time_step
        elif abs(nearest - self.out) >= REPIN:
            out = nearest
        if out is not None:
            total = self.starts[-1]
            self.ran_out = out >= total - 2 * self.cable.half[-1]
            self.out = float(np.clip(out, 2 * self.cable.half[0], total))
            self._pin()
            self._sort_segments()
        else:
            self._cap()
        self.cable.straighten_after(self.segment)

    def active(self, points: np.ndarray) -> np.ndarray:
        """The cable out of the balancer: from T to B."""
        return np.vstack([points[:self.segment + 1], self.anchor])
