"""A plain NumPy statement of the angle-accumulation metric (SPEC §4 with
the crossing rule of docs/angle_accumulation.md), kept separate from the C++
implementation so that `tetherplan check` and the tests recompute A_cc along
an independent code path. It does not subdivide: it reports the steps where
the cable direction turns by 45° or more (too sparse to be sure)."""

from __future__ import annotations

import numpy as np

SPARSE_STEP = np.pi / 4


def _wrap(a):
    return np.pi - np.mod(np.pi - a, 2 * np.pi)   # into (-pi, pi]


def reference_acc(tool_poses, anchors, tail, tail_normal, side_axis, beta):
    """(bending, phi_unwrapped, acc, acc_ee, acc_tool, sparse_steps) for
    (N, 4, 4) tool poses and (N, 3) anchors."""
    tool_poses = np.asarray(tool_poses, float)
    anchors = np.asarray(anchors, float)
    tail = np.asarray(tail, float)
    normal = np.asarray(tail_normal, float) / np.linalg.norm(tail_normal)
    u = np.asarray(side_axis, float)
    u = u - (u @ normal) * normal
    u /= np.linalg.norm(u)
    w = np.cross(normal, u)
    rotations = tool_poses[:, :3, :3]
    tails = np.einsum("nij,j->ni", rotations, tail) + tool_poses[:, :3, 3]
    alpha = np.einsum("nji,nj->ni", rotations, anchors - tails)  # R^T (a - T)
    alpha /= np.linalg.norm(alpha, axis=1, keepdims=True)
    bending = np.arccos(np.clip(alpha @ normal, -1.0, 1.0))
    side = alpha @ u
    phi = np.where(side >= 0.0, bending, -bending)
    phi = np.where(phi <= -np.pi, np.pi, phi)
    raw = np.diff(phi)
    # Where the sign of alpha.u flips, the crossing point decides: behind the
    # tail (nearer -v than w) the cable went round the back and keeps winding.
    s0, s1 = side[:-1], side[1:]
    flips = (s0 >= 0) != (s1 >= 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(flips, s0 / (s0 - s1), 0.0)
    crossing = alpha[:-1] + t[:, None] * (alpha[1:] - alpha[:-1])
    behind = flips & (-(crossing @ normal) > np.abs(crossing @ w))
    # Same side: the small change (phi = +pi and -pi are one direction at b = pi).
    steps = np.where(behind | ~flips, _wrap(raw), raw)
    turn = np.arccos(np.clip(np.einsum("ij,ij->i", alpha[:-1], alpha[1:]), -1.0, 1.0))
    sparse = np.flatnonzero(turn >= SPARSE_STEP)
    unwrapped = np.concatenate([[phi[0]], phi[0] + np.cumsum(steps)]) if len(phi) else phi
    acc_ee = np.maximum(0.0, unwrapped - beta)
    acc_tool = np.maximum(0.0, -unwrapped - np.pi / 2)
    return bending, unwrapped, acc_ee + acc_tool, acc_ee, acc_tool, sparse
