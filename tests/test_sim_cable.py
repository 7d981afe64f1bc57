"""The simulated cable on its own: a chain pinned at both ends settles under
gravity into the shape the planner models (the catenary of the core,
computed independently of PyBullet), stays attached, and comes to rest."""

import numpy as np

from tetherplan.verify.bullet_world import import_pybullet
from tetherplan import _core
from tetherplan.sim.cable import SimCable


def test_a_pinned_chain_settles_into_the_catenary():
    p = import_pybullet()
    client = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        p.setTimeStep(1 / 240, physicsClientId=client)
        start, end, length = np.array([0.0, 0.0, 1.5]), np.array([0.6, 0.2, 1.3]), 0.9
        expected = np.asarray(_core.catenary(start, end, length, 201, -1e9))
        # Laid out as a V of the right length (not the answer): the vertex
        # under the midpoint, its depth found by bisection.
        mid = (start + end) / 2
        lo, hi = 0.0, 1.0
        for _ in range(60):
            h = (lo + hi) / 2
            v = mid - [0, 0, h]
            lo, hi = (h, hi) if np.linalg.norm(v - start) + np.linalg.norm(end - v) < length else (lo, h)
        cable = SimCable(p, client, np.vstack([start, mid - [0, 0, lo], end]))
        assert abs(np.linalg.norm(np.diff(cable.points(), axis=0), axis=1).sum() - length) < 1e-3
        cable.pin_start_to_world(start)
        cable.pin_end_to_world(end)
        assert len(cable.pieces) > 1  # 45 segments: a cable of several pieces
        for _ in range(4 * 240 - 24):
            p.stepSimulation(physicsClientId=client)
        before = cable.points()
        for _ in range(24):
            p.stepSimulation(physicsClientId=client)
        points = cable.points()
        assert np.linalg.norm(points[0] - start) < 0.005 and np.linalg.norm(points[-1] - end) < 0.005
        assert SimCable.speed(before, points, 0.1) < 0.05  # coming to rest, nothing exploded (measured 0.03)
        # Every simulated point lies near the planner's curve (of a cable
        # without bending stiffness; the joints' friction gives it some).
        gaps = [np.linalg.norm(expected - q, axis=1).min() for q in points]
        assert max(gaps) < 0.02, max(gaps)  # measured 0.0035
        segment_lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
        assert abs(segment_lengths.sum() - length) < 0.005  # it does not stretch
    finally:
        p.disconnect(physicsClientId=client)
