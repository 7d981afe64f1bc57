"""The core's FCL narrow phase against closed-form geometry on random cases."""

import numpy as np
import pytest

from tetherplan.geometry.transforms import segment_pose
from tetherplan.world.scene import shape_distance


def segment_segment_distance(p1, q1, p2, q2):
    """Closed-form closest distance between segments (clamped parameters)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = d1 @ d1, d2 @ d2, d2 @ r
    c, b = d1 @ r, d1 @ d2
    denom = a * e - b * b
    s = np.clip((b * f - c * e) / denom, 0, 1) if denom > 1e-14 else 0.0
    t = (b * s + f) / e
    if t < 0:
        t, s = 0.0, np.clip(-c / a, 0, 1)
    elif t > 1:
        t, s = 1.0, np.clip((b - c) / a, 0, 1)
    return np.linalg.norm((p1 + d1 * s) - (p2 + d2 * t))


def point_box_distance(p, half):
    return np.linalg.norm(np.maximum(np.abs(p) - half, 0.0))


def segment_box_distance(a, b, half):
    """Distance from a segment to an axis-aligned box at the origin: convex in
    the segment parameter, so golden-section search converges to the minimum."""
    lo, hi = 0.0, 1.0
    g = (np.sqrt(5) - 1) / 2
    f = lambda t: point_box_distance(a + t * (b - a), half)
    for _ in range(200):
        m1, m2 = hi - g * (hi - lo), lo + g * (hi - lo)
        if f(m1) < f(m2):
            hi = m2
        else:
            lo = m1
    return min(f(0.0), f(1.0), f((lo + hi) / 2))


def capsule(radius, a, b):
    return {"kind": "capsule", "dims": [radius, float(np.linalg.norm(b - a)), 0]}, segment_pose(a, b)


def test_capsule_capsule_matches_closed_form():
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(300):
        p1, q1, p2, q2 = rng.uniform(-0.3, 0.3, (4, 3))
        r1, r2 = rng.uniform(0.003, 0.05, 2)
        expected = segment_segment_distance(p1, q1, p2, q2) - r1 - r2
        (sa, pa), (sb, pb) = capsule(r1, p1, q1), capsule(r2, p2, q2)
        d, hit = shape_distance(sa, pa, sb, pb)
        if abs(expected) < 1e-6:
            continue
        checked += 1
        assert hit == (expected < 0), (expected, d)
        if expected > 0:
            assert d == pytest.approx(expected, abs=1e-6)
    assert checked > 250


def test_capsule_box_matches_closed_form():
    rng = np.random.default_rng(2)
    checked = 0
    for _ in range(300):
        half = rng.uniform(0.02, 0.2, 3)
        a, b = rng.uniform(-0.4, 0.4, (2, 3))
        radius = rng.uniform(0.003, 0.03)
        expected = segment_box_distance(a, b, half) - radius
        sa, pa = capsule(radius, a, b)
        d, hit = shape_distance(sa, pa, {"kind": "box", "dims": (2 * half).tolist()}, np.eye(4))
        if abs(expected) < 1e-5:
            continue
        checked += 1
        assert hit == (expected < 0), (expected, d)
        if expected > 0:
            assert d == pytest.approx(expected, abs=1e-5)
    assert checked > 250


def test_segment_through_box_collides():
    box = {"kind": "box", "dims": [0.1, 0.1, 0.1]}
    rng = np.random.default_rng(3)
    for _ in range(100):
        # A long thin capsule through a random interior point of the box.
        inside = rng.uniform(-0.04, 0.04, 3)
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        a, b = inside - 0.5 * direction, inside + 0.5 * direction
        sa, pa = capsule(0.002, a, b)
        assert shape_distance(sa, pa, box, np.eye(4))[1]
        # The same segment moved clear of the box (the box's bounding sphere
        # has radius 0.087) does not.
        offset = np.cross(direction, rng.normal(size=3))
        offset = 0.2 * offset / np.linalg.norm(offset)
        sa, pa = capsule(0.002, a + offset - inside, b + offset - inside)
        assert not shape_distance(sa, pa, box, np.eye(4))[1]
