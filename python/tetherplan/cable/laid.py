"""The fixed-end cable beyond the slider as it lies along a whole motion
(`slack_model: laid`, SPEC §6.4; the rule is the core's `lay_cable`), and
the cable's layout at the start, which the planner and the replay share."""

from __future__ import annotations

import numpy as np

from .. import _core
from ..geometry.transforms import frame_along

BORE_EXIT = 0.03          # m the resting cable runs on past the slider's bore before it turns
RESTING_POINTS = 40       # points of the resting cable's slack part
EXIT_LENGTH = 0.03        # m a held cable runs on along the bore before it hangs (the core's exit_length)
TAIL_SLACK = 0.03         # m of slack T -> S keeps where T comes nearer (the core's tail_slack)
FLOOR_MARGIN = 0.001      # m between a cable lying on the table and the table top


class CableTooShort(ValueError):
    """The cable cannot run from T through the resting slider to F."""


def resting_cable(first_cable, slider_pose, length: float, anchor, floor_z: float,
                  over_lip_towards_anchor: bool = False) -> np.ndarray:
    """The whole cable at the start, from T through the resting slider: out
    of its bore along its axis and over its lip (as a real cable leaves it,
    not folded at its centre), then hanging to F with the length left, a
    catenary resting on the table where it would sink. `first_cable`: the
    plan's first polyline T -> ... S -> ..., `slider_pose` the resting
    slider's (None: no slider on the cable, the cable hangs from T). The
    cable turns over the lip the way the polyline leaves S, or towards F
    with `over_lip_towards_anchor` (a rope's plan, whose polyline leaves S
    the way the rope settled, or passes beside it): then only T, the
    slider's pose and F decide the layout."""
    planned = np.asarray(first_cable, float)
    anchor = np.asarray(anchor, float)
    head = planned[:1]
    if slider_pose is not None and len(planned) >= 3:
        pose = np.asarray(slider_pose, float)
        # S is the polyline's second point in the per-state models, a later
        # one in a rope's (which has points of its own between T and S).
        at = np.flatnonzero(np.linalg.norm(planned[1:-1] - pose[:3, 3], axis=1) < 1e-6)
        if len(at) or over_lip_towards_anchor:
            j = int(at[0]) + 1 if len(at) else None
            s = pose[:3, 3]
            axis = pose[:3, 2] * np.sign(pose[:3, 2] @ (s - planned[0]) or 1.0)
            side = (anchor if over_lip_towards_anchor else planned[j + 1]) - s
            side -= (side @ axis) * axis
            side = side / np.linalg.norm(side) if np.linalg.norm(side) > 1e-9 else frame_along(np.zeros(3), axis)[:3, 0]
            exit_point = s + BORE_EXIT * axis
            head = np.vstack([planned[0], s, exit_point, exit_point + 2 * BORE_EXIT * side])
    rest = float(length) - float(np.linalg.norm(np.diff(head, axis=0), axis=1).sum())
    if rest <= np.linalg.norm(anchor - head[-1]) + 1e-6:
        raise CableTooShort(f"the cable ({length} m) does not reach its fixed end {anchor.tolist()} through the "
                            f"resting slider")
    slack = np.asarray(_core.catenary(head[-1], anchor, rest, RESTING_POINTS, floor_z), float)
    return np.vstack([head, slack[1:]])


def lying_height(table_top: float, cable_radius: float) -> float:
    """The height of a cable's centre where it lies on the table: the
    planner's floor for the modelled cable and the replay's for its layout."""
    return float(table_top) + float(cable_radius) + FLOOR_MARGIN


def lying_part(cable, floor_z: float, anchor) -> np.ndarray:
    """The points of a cable resting on the table, from the first to F (F
    alone when none does)."""
    cable = np.asarray(cable, float)
    on = cable[cable[:, 2] <= floor_z + 1e-6]
    return np.vstack([on[:-1], anchor]) if len(on) else np.asarray(anchor, float)[None]


def exits(tails: np.ndarray, slider_poses: np.ndarray) -> np.ndarray:
    """(N, 3) the bore's axis of each slider pose, pointing away from T."""
    axes = slider_poses[:, :3, 2]
    sliders = slider_poses[:, :3, 3]
    sign = np.sign(np.einsum("ij,ij->i", axes, sliders - tails))
    return axes * np.where(sign == 0, 1.0, sign)[:, None]


def lay(first_cable, tails: np.ndarray, slider_poses: np.ndarray, length: float, anchor, floor_z: float) -> np.ndarray:
    """(N, K, 3) the cable T -> S -> F of each state whose slider pose is
    given (in order, the slider on the cable throughout), laid from the
    layout at the start (`resting_cable` of the plan's first polyline and
    the first slider pose)."""
    tails, poses = np.asarray(tails, float), np.asarray(slider_poses, float)
    start = resting_cable(first_cable, poses[0], length, anchor, floor_z)
    return np.asarray(_core.lay_cable(tails, poses[:, :3, 3], exits(tails, poses), lying_part(start, floor_z, anchor),
                                      float(length), float(floor_z), exit_length=EXIT_LENGTH, tail_slack=TAIL_SLACK))


def lay_states(cell, states) -> None:
    """Each state's cable T -> S -> F laid along the motion, from the layout
    at the start (the replay's), for every state with the slider on the
    cable (held, resting or clamped); the others keep theirs."""
    on_cable = [i for i, s in enumerate(states) if s.slider_pose is not None]
    if not on_cable:
        return
    cables = lay(states[0].cable, np.array([states[i].cable[0] for i in on_cable]),
                 np.array([states[i].slider_pose for i in on_cable]), cell.cable_length, cell.anchor,
                 cell.cable_shape.floor_z)
    for i, cable in zip(on_cable, cables):
        states[i].cable = cable
