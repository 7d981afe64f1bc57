"""Argument checks shared by the public API: they turn bad numbers into
ValueErrors that name the argument before anything reaches the C++ core."""

from __future__ import annotations

import math

import numpy as np

RIGID_TOLERANCE = 1e-6
_BOTTOM_ROW = np.array([0.0, 0.0, 0.0, 1.0])


def real_array(value, name: str, expected: str) -> np.ndarray:
    """A float64 C-contiguous array (no copy when the input already is one),
    refusing complex numbers and non-numbers (None, strings) instead of
    letting numpy drop imaginary parts or turn None into NaN."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected {expected}") from exc
    if raw.dtype.kind not in "biuf":
        raise ValueError(f"{name}: expected {expected}, got {value!r}"[:300])
    return np.ascontiguousarray(raw, dtype=float)


def joint_vector(value, dof: int, name: str) -> np.ndarray:
    q = real_array(value, name, f"{dof} numbers")
    if q.shape != (dof,):
        raise ValueError(f"{name}: expected shape ({dof},), got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"{name}: contains NaN or inf: {q.tolist()}")
    return q


def joint_matrix(value, dof: int, name: str) -> np.ndarray:
    q = real_array(value, name, f"an (N, {dof}) array of numbers")
    if q.ndim != 2 or q.shape[1] != dof:
        raise ValueError(f"{name}: expected shape (N, {dof}), got {q.shape}")
    bad = ~np.all(np.isfinite(q), axis=1)
    if bad.any():
        raise ValueError(f"{name}: row {int(np.argmax(bad))} contains NaN or inf")
    return q


def _rigid_problem(m: np.ndarray) -> str | None:
    # On the 16 numbers as Python floats, not numpy calls: this runs on
    # every pose the scene is given, thousands of times per plan, and a
    # handful of numpy reductions on a 4x4 cost ten times the arithmetic.
    v = m.ravel().tolist()
    if not all(math.isfinite(x) for x in v):
        return "contains NaN or inf"
    if max(abs(v[12]), abs(v[13]), abs(v[14]), abs(v[15] - 1.0)) > 1e-9:
        return f"bottom row must be [0, 0, 0, 1], got {v[12:16]}"
    columns = (v[0:9:4], v[1:10:4], v[2:11:4])   # (r0j, r1j, r2j) for j = 0, 1, 2
    for i in range(3):
        for j in range(i, 3):
            dot = sum(a * b for a, b in zip(columns[i], columns[j]))
            if abs(dot - (1.0 if i == j else 0.0)) > RIGID_TOLERANCE:
                return "rotation part is not orthonormal"
    (a, d, g), (b, e, h), (c, f, k) = columns
    if a * (e * k - f * h) - b * (d * k - f * g) + c * (d * h - e * g) < 0.0:
        return "rotation part has determinant -1 (a reflection)"
    return None


def pose(value, name: str) -> np.ndarray:
    m = real_array(value, name, "a 4x4 homogeneous transform")
    if m.shape != (4, 4):
        raise ValueError(f"{name}: expected shape (4, 4), got {m.shape}")
    problem = _rigid_problem(m)
    if problem:
        raise ValueError(f"{name}: not a rigid transform: {problem}")
    return m


def pose_stack(value, name: str) -> np.ndarray:
    m = real_array(value, name, "an (N, 4, 4) array of transforms")
    if m.ndim != 3 or m.shape[1:] != (4, 4):
        raise ValueError(f"{name}: expected shape (N, 4, 4), got {m.shape}")
    r = m[:, :3, :3]
    with np.errstate(invalid="ignore"):
        orth = np.abs(np.einsum("nji,njk->nik", r, r) - np.eye(3)).max(axis=(1, 2), initial=0.0)
        bad = (
            ~np.isfinite(m).all(axis=(1, 2))
            | (np.abs(m[:, 3] - [0.0, 0.0, 0.0, 1.0]).max(axis=1, initial=0.0) > 1e-9)
            | ~(orth <= RIGID_TOLERANCE)
            | (np.linalg.det(np.nan_to_num(r)) < 0.0)
        )
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f"{name}[{i}]: not a rigid transform: {_rigid_problem(m[i])}")
    return m
