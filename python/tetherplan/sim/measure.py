"""What the simulation measures on the cable, per state: how far it is from
the planned polyline, how it bends at T."""

from __future__ import annotations

import numpy as np

SAMPLE_SPACING = 0.005    # m: polylines are compared at points this close


def densify(polyline, spacing: float = SAMPLE_SPACING) -> np.ndarray:
    """Points along the polyline no further apart than `spacing`, its vertices included."""
    polyline = np.asarray(polyline, float)
    out = [polyline[:1]]
    for a, b in zip(polyline[:-1], polyline[1:]):
        count = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing)))
        t = np.linspace(0.0, 1.0, count + 1)[1:, None]
        out.append(a + t * (b - a))
    return np.concatenate(out)


def point_to_polyline(points, polyline) -> np.ndarray:
    """Distance from each point to the nearest point of the polyline's segments."""
    points = np.asarray(points, float)[:, None, :]
    a = np.asarray(polyline, float)[:-1][None]
    d = np.asarray(polyline, float)[1:][None] - a
    length2 = np.maximum(np.einsum("...k,...k->...", d, d), 1e-18)
    t = np.clip(np.einsum("...k,...k->...", points - a, d) / length2, 0.0, 1.0)
    nearest = a + t[..., None] * d
    return np.linalg.norm(points - nearest, axis=2).min(axis=1)


def deviation(simulated, planned) -> float:
    """Hausdorff distance between two polylines (each sampled densely
    against the other's segments): how far the simulated cable strays from
    the planned one, and how far the plan's cable is from anything simulated."""
    one = point_to_polyline(densify(simulated), planned).max()
    other = point_to_polyline(densify(planned), simulated).max()
    return float(max(one, other))


def point_at_length(polyline, s: float) -> np.ndarray:
    """The point at arc length s along the polyline (its end if shorter)."""
    polyline = np.asarray(polyline, float)
    lengths = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    if s >= cumulative[-1]:
        return polyline[-1]
    k = int(np.searchsorted(cumulative, s, side="right") - 1)
    return polyline[k] + (s - cumulative[k]) / lengths[k] * (polyline[k + 1] - polyline[k])


def bending(tail_point, tail_normal, polyline, probe: float) -> float:
    """Angle at T between the tail normal and the direction to the cable's
    point `probe` metres along it (the planner's bending angle, measured on
    a cable that curves)."""
    direction = point_at_length(polyline, probe) - np.asarray(tail_point, float)
    norm = np.linalg.norm(direction)
    if norm < 1e-9:
        return 0.0
    return float(np.arccos(np.clip(direction @ np.asarray(tail_normal, float) / norm, -1.0, 1.0)))


def length(polyline) -> float:
    return float(np.linalg.norm(np.diff(np.asarray(polyline, float), axis=0), axis=1).sum())
