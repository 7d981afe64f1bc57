"""The fixed-end cable carried through a whole motion as a rope of point
masses (`slack_model: rope`, SPEC §6.4; the rule is the core's
`carry_rope`): it starts from the layout the replay starts from
(`cable.laid.resting_cable`), lies on the table held by friction, hangs
from the slider's bore and carries the weight of a slider let go. Its
physical constants are the simulated cable's (cable.physical)."""

from __future__ import annotations

import numpy as np

from .. import _core
from ..verify.bullet_world import TABLE, TABLE_TOP
from .laid import FLOOR_MARGIN, lying_height, resting_cable
from .physical import BORE_CLEARANCE, LINEAR_DENSITY, LINK_LENGTH, RING_ROD_RADIUS, TABLE_FRICTION

NONE, BORE, CLAMPED = 0, 1, 2
STATE_SECONDS = 0.05      # the replay's default time per state
SUBSTEPS = 24             # the replay's steps per state (1/480 s)
SETTLE_SECONDS = 1.0      # the replay's settling at the first state
# 1/s: a limp chain's swinging dies out within a second or so, as the
# simulated cable's joint friction makes it.
DAMPING = 2.0
# m a rope's polyline may exceed the cable's length where S is put on it:
# S is at most the bore's clearance off the rope, and the detour to it and
# back at most twice that.
THROUGH_S_ALLOWANCE = 2 * BORE_CLEARANCE


def slider_modes(states) -> tuple[np.ndarray, np.ndarray]:
    """Per state, the slider's pose ((N, 4, 4), identity where it has none)
    and mode: BORE where a hand holds it or it rests in its holder before a
    hand first takes it, CLAMPED where a hand has let it go, NONE without
    a slider."""
    poses, modes, taken = [], [], False
    for s in states:
        pose = s.get("slider_pose") if isinstance(s, dict) else s.slider_pose
        arm = s.get("slider_arm") if isinstance(s, dict) else s.slider_arm
        taken = taken or bool(arm)
        poses.append(np.eye(4) if pose is None else np.asarray(pose, float))
        modes.append(NONE if pose is None else BORE if arm or not taken else CLAMPED)
    return np.array(poses), np.array(modes, dtype=np.int32)


def rope_options(radius: float, slider_mass: float) -> "_core.RopeOptions":
    options = _core.RopeOptions()
    options.state_seconds, options.substeps, options.settle_seconds = STATE_SECONDS, SUBSTEPS, SETTLE_SECONDS
    options.linear_density, options.slider_mass, options.radius = LINEAR_DENSITY, float(slider_mass), float(radius)
    options.friction, options.bore_clearance, options.damping = TABLE_FRICTION, BORE_CLEARANCE, DAMPING
    options.ring_tube, options.table_gap = RING_ROD_RADIUS, FLOOR_MARGIN
    return options


def boxes(obstacles) -> tuple[np.ndarray, np.ndarray]:
    """The table first, then each box obstacle ({"center", "size", "yaw"}),
    as (B, 4, 4) poses and (B, 3) half extents. The rope passes through
    other shapes; a plan's check of the carried cable against the scene
    still finds it there."""
    poses, halves = [], []
    for box in [TABLE, *obstacles]:
        if box.get("type", "box") != "box":
            continue
        yaw = float(box.get("yaw", 0.0))
        pose = np.eye(4)
        pose[:3, :3] = [[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]]
        pose[:3, 3] = box["center"]
        poses.append(pose)
        halves.append(np.asarray(box["size"], float) / 2)
    return np.array(poses), np.array(halves)


def carry(first_cable, tails, poses, modes, length: float, anchor, radius: float, slider_mass: float,
          obstacles=()) -> tuple[np.ndarray, np.ndarray]:
    """(N, K, 3) the cable from T to F at each state and (N,) the link a
    let-go slider grips (-1 where none does), carried from the layout at
    the start."""
    first_pose = next((p for p, m in zip(poses, modes) if m != NONE), None)
    floor = lying_height(TABLE_TOP, radius)
    # Laid out as the replay lays out a rope's plan: over the bore's lip
    # towards F (cable.laid.resting_cable).
    layout = resting_cable(first_cable, first_pose, length, anchor, floor, over_lip_towards_anchor=True)
    box_poses, box_halves = boxes(obstacles)
    points, clamped = _core.carry_rope(np.asarray(layout, float), LINK_LENGTH, np.asarray(tails, float),
                                        np.asarray(poses, float), np.asarray(modes, np.int32), box_poses,
                                        box_halves, rope_options(radius, slider_mass))
    return np.asarray(points), np.asarray(clamped)


def rope_states(cell, states, obstacles) -> None:
    """Each state's cable T -> F carried through the motion as a rope, from
    the layout at the start (the replay's), for a plan whose slider is on
    the cable throughout (held, resting or clamped); `obstacles`, the
    task's. A slider let go goes where the rope carries it: its states'
    slider is the middle of the link the core has it grip."""
    if not states or any(s.slider_pose is None for s in states):
        return
    poses, modes = slider_modes(states)
    cables, clamped = carry(states[0].cable, [s.cable[0] for s in states], poses, modes, cell.cable_length,
                            cell.anchor, cell.cable_radius, cell.slider.mass, obstacles)
    for state, cable, link in zip(states, cables, clamped):
        if link >= 0:
            middle = 0.5 * (cable[link] + cable[link + 1])
            state.slider_pose = np.array(state.slider_pose, float)
            state.slider_pose[:3, 3] = middle
            if state.slider is not None:
                state.slider = middle
        state.cable = through_slider(cable, state.slider)


def _nearest_link(cable: np.ndarray, point) -> int:
    """The link of a polyline nearest a point."""
    p = np.asarray(point, float)
    a, b = cable[:-1], cable[1:]
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-15), 0.0, 1.0)
    return int(np.argmin(np.linalg.norm(a + t[:, None] * d - p, axis=1)))


def through_slider(cable: np.ndarray, slider) -> np.ndarray:
    """The rope's points with the slider's centre S put in where the rope
    passes it (within the bore's clearance): the plan's cable runs through
    S, as every model's does. That detour makes the polyline up to
    THROUGH_S_ALLOWANCE longer than the rope."""
    if slider is None:
        return cable
    k = _nearest_link(cable, slider)
    return np.vstack([cable[:k + 1], np.asarray(slider, float)[None], cable[k + 1:]])


def slack_model(result: dict) -> str | None:
    """A result's fixed-end cable model (older results record it in their task only)."""
    return result["cable"].get("slack_model") or (result.get("task") or {}).get("cable", {}).get("slack_model")


def length_allowance(slack_model) -> float:
    """How much longer than the cable a plan's polyline may be: a rope's
    detour through S (twice the bore's clearance), nothing for the others."""
    return THROUGH_S_ALLOWANCE if slack_model == "rope" else 0.0
