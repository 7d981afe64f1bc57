"""The held cable where it passes the slider, for arrays of plan states:
how sharply it turns there, and how far the slider's hole is held off the
cable leaving it. A simulated cable pulled taut through the slider's bore
strays from the plan with both (analysis.replay_summary reports them where
it strays most)."""

from __future__ import annotations

import numpy as np


def _unit_rows(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    norms = np.linalg.norm(v, axis=1)
    return v / np.where(norms > 1e-12, norms, 1.0)[:, None], norms > 1e-12


def slider_folds(cables) -> np.ndarray:
    """(N,) rad between T -> S and the first stretch beyond S, for (N, K>=3, 3)
    polylines T, S, beyond...; 0 where a stretch has no length."""
    cables = np.asarray(cables, float)
    into, a = _unit_rows(cables[:, 1] - cables[:, 0])
    out, b = _unit_rows(cables[:, 2] - cables[:, 1])
    cos = np.clip(np.einsum("ij,ij->i", into, out), -1.0, 1.0)
    return np.where(a & b, np.arccos(cos), 0.0)


def slider_tilts(slider_poses, cables) -> np.ndarray:
    """(N,) rad between each slider's hole (the z axis of its (N, 4, 4) pose,
    either way along it) and the cable leaving it (S -> the next point);
    0 where that stretch has no length."""
    axes = np.asarray(slider_poses, float)[:, :3, 2]
    cables = np.asarray(cables, float)
    out, ok = _unit_rows(cables[:, 2] - cables[:, 1])
    cos = np.clip(np.abs(np.einsum("ij,ij->i", axes, out)), 0.0, 1.0)
    return np.where(ok, np.arccos(cos), 0.0)
