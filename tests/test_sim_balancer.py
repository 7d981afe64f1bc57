"""The simulated balancer on its own: the tool's end of the cable is pulled
away from B, and the balancer pays out what that takes, holding the cable
at B, whatever shape the stored cable had inside it."""

import numpy as np

from tetherplan.verify.bullet_world import import_pybullet
from tetherplan.sim.balancer import Balancer
from tetherplan.sim.cable import SimCable

TIME_STEP = 1 / 480
TENSION = 10.0


def test_the_balancer_pays_out_a_pulled_cable_from_a_folded_store():
    p = import_pybullet()
    client = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        p.setTimeStep(TIME_STEP, physicsClientId=client)
        start, anchor = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, 1.4])
        # The stored cable folded back down beside the outlet: a drum keeps
        # it however it likes, the cable coming out must not depend on it.
        store = [anchor + [0.03, 0.0, 0.0], anchor + [0.03, 0.0, -0.3]]
        cable = SimCable(p, client, np.vstack([start, anchor, *store]))
        pin = cable.pin_start_to_world(start)
        balancer = Balancer(cable, anchor, TENSION, TIME_STEP, out=0.4)
        end = np.array([0.15, 0.0, 0.8])
        steps = int(0.8 / TIME_STEP)  # 0.33 m/s, 0.22 m more cable out
        worst = 0.0
        for k in range(1, steps + 241):
            tail = start + min(1.0, k / steps) * (end - start)
            p.changeConstraint(pin, jointChildPivot=tail.tolist(), maxForce=500.0, physicsClientId=client)
            balancer.before_step()
            p.stepSimulation(physicsClientId=client)
            balancer.after_step()
            worst = max(worst, balancer.gap())
        assert not balancer.ran_out
        # The cable's point at the outlet stays at B (measured 0.004 m; with
        # the store left folded it was dragged 0.055 m from B).
        assert worst < 0.02, worst
        active = balancer.active(cable.points())
        assert abs(np.linalg.norm(np.diff(active, axis=0), axis=1).sum() - np.linalg.norm(end - anchor)) < 0.01
        assert 0.5 * TENSION < balancer.pull < 2.0 * TENSION
    finally:
        p.disconnect(physicsClientId=client)


def test_straightening_lays_the_cable_after_a_segment_on_its_line():
    p = import_pybullet()
    client = p.connect(p.DIRECT)
    try:
        polyline = np.array([[0.0, 0.0, 1.0], [0.3, 0.0, 1.0], [0.3, 0.3, 1.2], [0.0, 0.3, 1.5]])
        cable = SimCable(p, client, polyline)
        before = cable.points()
        cable.straighten_after(12)  # in the second of six pieces
        after = cable.points()
        assert np.allclose(after[:14], before[:14])
        axis = (after[13] - after[12]) / np.linalg.norm(after[13] - after[12])
        off_line = np.linalg.norm(np.cross(after[12:] - after[12], axis), axis=1)
        assert off_line.max() < 1e-9
        lengths = np.linalg.norm(np.diff(after, axis=0), axis=1)
        assert np.allclose(lengths, np.linalg.norm(np.diff(before, axis=0), axis=1))
    finally:
        p.disconnect(physicsClientId=client)


def test_a_diagonal_cable_paying_out_is_pulled_with_the_tension():
    """PyBullet caps a constraint's force per world axis: a pin capped at
    the tension pulls a cable along (1, 1, 1) with up to sqrt(3) times it."""
    p = import_pybullet()
    client = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        p.setTimeStep(TIME_STEP, physicsClientId=client)
        anchor = np.array([0.0, 0.0, 1.4])
        down = -np.ones(3) / np.sqrt(3)
        start = anchor + 0.4 * down
        cable = SimCable(p, client, np.vstack([start, anchor, anchor - 0.3 * down]))
        pin = cable.pin_start_to_world(start)
        balancer = Balancer(cable, anchor, TENSION, TIME_STEP, out=0.4)
        pulls = []
        steps = int(1.0 / TIME_STEP)
        for k in range(1, steps + 1):
            tail = start + 0.15 * k / steps * down  # paid out at 0.15 m/s
            p.changeConstraint(pin, jointChildPivot=tail.tolist(), maxForce=500.0, physicsClientId=client)
            balancer.before_step()
            p.stepSimulation(physicsClientId=client)
            balancer.after_step()
            if k > steps // 4:
                pulls.append(balancer.pull)
        # Measured 10.1 N median; capped per axis at the tension it was 17.0 N.
        assert abs(np.median(pulls) - TENSION) < 0.15 * TENSION, np.median(pulls)
        assert balancer.gap() < 0.02
    finally:
        p.disconnect(physicsClientId=client)
