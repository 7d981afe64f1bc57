"""A plain NumPy statement of the angle-accumulation metric (SPEC §4), kept
separate from the C++ implementation so that `tetherplan check` and the tests
recompute A_cc along an independent code path. It does not subdivide: it
reports where consecutive states turn the cable by pi/2 or more."""

from __future__ import annotations

import numpy as np


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def reference_acc(tool_poses, anchors, tail, tail_normal, side_axis, beta):
    """(bending, phi_unwrapped, acc, acc_ee, acc_tool, sparse_steps) for
    (N, 4, 4) tool poses and (N, 3) anchors."""
    tool_poses = np.asarray(tool_poses, float)
    anchors = np.asarray(anchors, float)
    tail = np.asarray(tail, float)
    normal = np.asarray(tail_normal, float) / np.linalg.norm(tail_normal)
    u = np.asarray(side_axis, float)
    rotations = tool_poses[:, :3, :3]
    tails = np.einsum("nij,j->ni", rotations, tail) + tool_poses[:, :3, 3]
    alpha = np.einsum("nji,nj->ni", rotations, anchors - tails)  # R^T (a - T)
    alpha /= np.linalg.norm(alpha, axis=1, keepdims=True)
    bending = np.arccos(np.clip(alpha @ normal, -1.0, 1.0))
    # The cable's angle about w = υ × u, in the (υ, u) plane (docs/angle_accumulation.md).
    phi = np.arctan2(alpha @ u, alpha @ normal)
    phi = np.where(phi <= -np.pi, np.pi, phi)
    steps = _wrap(np.diff(phi))
    # wrap() maps pi to -pi; a half-turn step is ambiguous either way.
    sparse = np.flatnonzero(np.abs(steps) >= np.pi / 2)
    unwrapped = np.concatenate([[phi[0]], phi[0] + np.cumsum(steps)]) if len(phi) else phi
    acc_ee = np.maximum(0.0, unwrapped - beta)
    acc_tool = np.maximum(0.0, -unwrapped - np.pi / 2)
    return bending, unwrapped, acc_ee + acc_tool, acc_ee, acc_tool, sparse
