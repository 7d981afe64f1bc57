"""The tool arm's own motion (OMMS) as O+C plans it: with room kept behind
the tail for the cable and the slider (a capsule alpha_s long travelling
with the tool, WorkCell.tail_stub, and the straight cable from its end to
the balancer checked), so that the CMMS finds slider placements all along
it. A tail that swings into the robot's own arm leaves the slider nowhere
to go; a stretch like that costs the CMMS its whole bridge budget and
then the tool grasp.

The room is kept along one direction in the tool frame for the whole
sequence where that can be planned; where it cannot (a goal with the tail
near the table or the arm leaves no room along it), each transfer keeps
the room it can: along υ or one of the relaxed placements' tilts, full
length or shorter, the first whose two ends are clear and whose motion is
found; then (with a balancer) a room that may turn from one of those
stretches to another along the motion, as the slider's placement may; only
a transfer with none of these is planned without room."""

from __future__ import annotations

from contextlib import contextmanager, nullcontext

import numpy as np

from ...errors import MotionEndInvalid, PlanningError, TimeBudgetSpent
from ...geometry.transforms import frame_along
from ...world.scene import TABLE_TOP
from ..cell import SLIDER_OBJECT, TAIL_STUB_OBJECT, TOOL_OBJECT, WorkCell
from ..omms import plan_pick, plan_sequence, plan_transfer
from ..seeds import derive_seed
from ..sequence import Holder, arms_at, other_arm
from .candidates import TILTS_DEG, slider_placements

# Shorter rooms a transfer falls back to (fractions of alpha_s): the
# slider's relaxed placements scale alpha_s down to 0.75 too.
ROOM_SCALES = (1.0, 0.75, 0.5)
# Rooms with both ends clear whose motion is searched per transfer before
# it is planned without room: each failed search spends the RRT's whole
# node budget.
ROOM_SEARCHES = 2


def slider_rest_pose(cell: WorkCell, task) -> np.ndarray:
    """The slider where it rests on the cable, slider_rest from T, its hole
    along the cable there."""
    return frame_along(task.slider_rest_position(), task.slider_rest_direction())


def room_directions(cell: WorkCell, alpha_s: float, steep: bool = True) -> np.ndarray:
    """(D, 3) unit directions in the tool frame the cable may leave the tail
    in: υ (Eq. 5) first, then the tilts of the relaxed placements, the
    steep ones last (with `steep`)."""
    offsets, _ = slider_placements(cell.tool.tail_normal, alpha_s, relaxed=True, steep=steep)
    directions = offsets / np.linalg.norm(offsets, axis=1, keepdims=True)
    keep = [0] + [i for i in range(1, len(directions)) if np.linalg.norm(directions[i] - directions[0]) > 1e-9]
    return directions[keep]


def steep_room(cell: WorkCell, direction) -> bool:
    """Is `direction` (a room's, tool frame; None for no room) one of the
    steep tilts (candidates.STEEP_TILTS_DEG)? The slider is then to be held
    along it, and its placements must include them."""
    if direction is None:
        return False
    v = cell.tool.tail_normal / np.linalg.norm(cell.tool.tail_normal)
    return float(np.degrees(np.arccos(np.clip(direction @ v, -1.0, 1.0)))) > TILTS_DEG[-1] + 1.0


def cable_room_at_goals(cell, arm, slider_arm, candidates, alpha_s, clock) -> list[int | None]:
    """Per (grasp, goal joints) candidate: the first of room_directions d
    for which the cable T -> T + alpha_s d -> anchor is clear of the robot
    and the environment at every goal (the tool in the hand, the other arm
    at home), or None."""
    robot, scene = cell.robot, cell.scene
    directions = room_directions(cell, alpha_s)
    gentle = len(room_directions(cell, alpha_s, steep=False))
    home = robot.home(slider_arm)
    out = []
    scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT])
    try:
        for k, q_goals in candidates:
            object_in_tcp = cell.grasps[arm].object_in_tcp[k]
            goals = q_goals[1:]
            tools = robot.fk_batch(arm, goals) @ object_in_tcp
            tails = np.einsum("nij,j->ni", tools[:, :3, :3], cell.tool.tail) + tools[:, :3, 3]
            found = None
            # The gentle directions first, the steep ones only for a grasp
            # with no room along those (the first clear one either way).
            for first, last in ((0, gentle), (gentle, len(directions))):
                clear = _clear_at_every_goal(cell, arm, object_in_tcp, goals, tools, tails, directions[first:last],
                                             alpha_s, home, clock)
                if clear.any():
                    found = first + int(np.argmax(clear))
                    break
            out.append(found)
    finally:
        scene.set_cable(radius=cell.cable_radius)
    return out


def _clear_at_every_goal(cell, arm, object_in_tcp, goals, tools, tails, directions, alpha_s, home, clock):
    """(D,) whether the cable T -> T + alpha_s d -> anchor is clear at every
    goal, for each direction d; every direction at every goal in one batch
    of D * G states."""
    robot, scene = cell.robot, cell.scene
    d_count, g_count = len(directions), len(goals)
    stretch = tails[None] + alpha_s * np.einsum("gij,dj->dgi", tools[:, :3, :3], directions)
    cables = np.stack([np.broadcast_to(tails, stretch.shape), stretch,
                       np.broadcast_to(cell.anchor, stretch.shape)], axis=2).reshape(-1, 3, 3)
    joints = np.tile(goals, (d_count, 1))
    scene.attach(TOOL_OBJECT, arm, object_in_tcp)
    try:
        ok, _ = scene.check_states(arms_at(robot, arm, joints, np.repeat(home[None], len(joints), axis=0)), cables)
    finally:
        scene.detach(TOOL_OBJECT)
    clock.count("collision_checks", len(joints))
    return np.asarray(ok).reshape(d_count, g_count).all(axis=1)


def plan_omms_with_room_behind_the_tail(cell, task, arm, clock, k, q_goals, alpha_s, seed, direction=None):
    """The OMMS for tool grasp k with room behind the tail along
    `direction` (tool frame; υ by default) for the whole sequence. The
    resting slider stays in the scene, the stub and the cable allowed
    through it, which keeps the tool's first moves clear of where the cable
    hand takes the slider; where that cannot be planned (a goal that meets
    the slider's rest pose), without the resting slider, which is in the
    cable hand by then (the pick that the plan keeps is planned again with
    the slider held at rest). When neither can be planned, the room is kept
    transfer by transfer (plan_omms_with_room_per_transfer)."""
    bounds = slider_bounds(cell, task, other_arm(cell.robot, arm))
    for resting_slider in (True, False):
        try:
            with tail_room(cell, alpha_s, direction, resting_slider, bounds), \
                 (nullcontext() if resting_slider else without_resting_slider(cell, task)):
                return plan_sequence(cell, task, arm, clock, k, q_goals, seed)
        except PlanningError:
            clock.count("omms_without_tail_room" if not resting_slider else "omms_tail_room_retries")
    return plan_omms_with_room_per_transfer(cell, task, arm, clock, k, q_goals, alpha_s, seed, direction)


def plan_omms_with_room_per_transfer(cell, task, arm, clock, k, q_goals, alpha_s, seed, direction=None):
    """The OMMS for tool grasp k (the resting slider out of the scene),
    each transfer keeping the room behind the tail it can (_room_options);
    a transfer that keeps none is planned without room."""
    robot = cell.robot
    q_other = robot.home(other_arm(robot, arm))
    options = _room_options(cell, alpha_s, direction)
    bounds = slider_bounds(cell, task, other_arm(robot, arm))
    holder = Holder(arm, k)
    with without_resting_slider(cell, task):
        segments = plan_pick(cell, task, arm, k, q_goals[0], q_other, seed, clock)
        for i in range(1, len(q_goals)):
            stage = (f"transfer to {'the first goal' if i == 1 else f'goal {i}'} "
                     f"({task.goals[i - 1][0]})")
            segments.append(_transfer_with_room(cell, task, holder, q_goals[i - 1], q_goals[i], q_other,
                                                derive_seed(seed, 1 + i), clock, stage, options, bounds))
    return segments


def _room_options(cell: WorkCell, alpha_s: float, direction) -> list[tuple[float, np.ndarray]]:
    """(length, tool-frame direction) rooms a transfer tries, in order: full
    length before shorter, and at each length `direction` (the grasp's room
    at the goals, when it has one), then υ, then the tilts."""
    directions = list(room_directions(cell, alpha_s))
    if direction is not None:
        directions = [np.asarray(direction, float)] + [d for d in directions if np.linalg.norm(d - direction) > 1e-9]
    return [(scale * alpha_s, d) for scale in ROOM_SCALES for d in directions]


def _transfer_with_room(cell, task, holder, q_from, q_to, q_other, seed, clock, stage, options, bounds):
    """One transfer keeping the first room of `options` (one stretch for
    the whole motion) whose motion is found; else with room along any of
    them, state by state (_transfer_with_turning_room); else none."""
    searched = 0
    for length, direction in options:
        with tail_room(cell, length, direction, resting_slider=False, bounds=bounds):
            try:
                return plan_transfer(cell, task, holder, q_from, q_to, q_other, seed, clock, stage=stage)
            except MotionEndInvalid:
                continue  # known at once, before any search
            except TimeBudgetSpent:
                raise
            except PlanningError:
                searched += 1
                if searched == ROOM_SEARCHES:
                    break
    if cell.cable_mode == "balancer":
        try:
            return _transfer_with_turning_room(cell, task, holder, q_from, q_to, q_other, seed, clock, stage,
                                               options, bounds)
        except TimeBudgetSpent:
            raise
        except PlanningError:
            pass
    clock.count("transfers_without_tail_room")
    return plan_transfer(cell, task, holder, q_from, q_to, q_other, seed, clock, stage=stage)


def _transfer_with_turning_room(cell, task, holder, q_from, q_to, q_other, seed, clock, stage, options, bounds):
    """The transfer with, at every state, the straight cable T -> T +
    offset -> balancer clear along one of `options` at least, the slider
    end within `bounds` and the cable its margin off the robot (the CMMS's
    own tests for a placement): the room may turn from one stretch to
    another along the way, where no one stretch is clear at both ends. No
    stub: the slider's own room is left to the CMMS."""
    object_in_tcp = cell.grasps[holder.arm].object_in_tcp[holder.grasp]
    rotation = object_in_tcp[:3, :3]
    offsets = np.array([length * (rotation @ d) for length, d in options])
    tool_cable = (rotation @ cell.tool.tail + object_in_tcp[:3, 3], offsets[0], float(np.linalg.norm(offsets[0])),
                  cell.anchor, offsets[1:], *bounds)
    cell.scene.set_cable(radius=cell.cable_radius, robot_margin=cell.held_cable_robot_margin)
    try:
        segment = plan_transfer(cell, task, holder, q_from, q_to, q_other, seed, clock, stage=stage,
                                tool_cable=tool_cable)
    finally:
        cell.scene.set_cable(radius=cell.cable_radius)
    clock.count("transfers_with_turning_tail_room")
    return segment


def slider_bounds(cell: WorkCell, task, slider_arm: str) -> tuple:
    """(lowest height, reach centre, reach radius) a slider end of the
    room keeps: the slider's clearance above the table, and within the
    cable arm's reach (WorkCell.slider_reach): the CMMS finds no placement
    elsewhere, so a tool path whose room leaves them has a stretch no
    slider motion crosses."""
    return (TABLE_TOP + float(task.planner.get("slider_clearance", 0.05)), *cell.slider_reach(slider_arm))


@contextmanager
def tail_room(cell: WorkCell, length: float, direction, resting_slider: bool, bounds=None):
    """The tail stub on (WorkCell.tail_stub), `length` long along
    `direction` (υ when None), and the cable checked along it, its slider
    end within `bounds` (slider_bounds) when given; the resting slider, if
    it is there, is the cable arm's to take, and the cable runs along the
    stub and through it."""
    cell.tail_stub, cell.tail_stub_direction, cell.tail_stub_bounds = length, direction, bounds
    cell.ensure_tail_stub()
    cell.scene.allow_collision(TAIL_STUB_OBJECT, TOOL_OBJECT)
    if resting_slider:
        cell.scene.allow_collision(TAIL_STUB_OBJECT, SLIDER_OBJECT)
    cell.scene.set_cable(radius=cell.cable_radius,
                         ignore=[TAIL_STUB_OBJECT] + ([SLIDER_OBJECT] if resting_slider else []))
    try:
        yield
    finally:
        cell.tail_stub = cell.tail_stub_direction = cell.tail_stub_bounds = None
        cell.scene.set_cable(radius=cell.cable_radius)


@contextmanager
def without_resting_slider(cell: WorkCell, task):
    """The scene without the slider resting on the cable (put back at rest
    after): for the tool arm's own motions away from the start pose, where
    the slider is in the cable hand."""
    cell.scene.remove(SLIDER_OBJECT)
    try:
        yield
    finally:
        cell.scene.add_object(SLIDER_OBJECT, cell.slider.shapes, slider_rest_pose(cell, task),
                              offsets=cell.slider.offsets)
