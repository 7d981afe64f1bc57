"""The end of O+C: the cable arm lets the slider go where the path ends
and backs off; the slider clamps the cable, and with a balancer the cable
straightens and carries the slider onto T -> anchor.

The release is judged by the cable's final shape: the cable left behind
(straight T -> S' -> B with a balancer, T -> S -> F with a fixed end) must
be clear of the robot with the tool arm at the last goal and the cable arm
at home, and the cable arm's ways off the slider and home are planned
around the cable as it lies meanwhile (laid_cable.py). Before any of that,
the tool arm's configuration at the last goal is chosen so that the
released cable has room (`clear_last_goal`, other IK branches of the same
goal pose)."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ...errors import PlanningError, TimeBudgetSpent
from ...geometry.transforms import frame_along
from ..cell import SLIDER_OBJECT, TOOL_OBJECT, WorkCell
from ..omms import PRE_GRASP_DISTANCE, plan_motion
from ..seeds import derive_seed
from ..sequence import arms_at
from .clamp import clear_clamps, guided_positions
from .laid_cable import RELEASE_MARGIN, cable_as_obstacle, robot_links_touched

# Ways off the released slider, from the approach's own line (tried first)
# to sliding the open jaws off sideways, in their own plane (TCP x): the
# slider slides and turns onto the straightening cable, and the hand must be
# out of its way.
RETREAT_ANGLES = tuple(np.radians([0.0, 45.0, -45.0, 90.0, -90.0]))
SLIDE_ORDERS_RETREATS = 0.01   # m the released slider slides before its direction orders the ways off it
BRANCH_SEEDS = 24   # IK restarts from random seeds when looking for other branches of the last goal


@dataclass
class Release:
    q_held: np.ndarray   # the cable arm where it lets the slider go
    q_back: np.ndarray   # ... and where it has backed off to
    q_tool: np.ndarray   # the tool arm meanwhile, at the last goal
    back: np.ndarray | None = None   # (N, dof) q_held -> q_back, planned around the held cable
    home: np.ndarray | None = None   # (N, dof) q_back -> home, planned around the released cable
    held_pose: np.ndarray | None = None   # 4x4, the slider where it is let go
    carry: np.ndarray | None = None  # (M, dof) the cable arm carrying the slider there first (fixed end), start excluded


def release_meets_the_tool(cell: WorkCell, task, tool_pose: np.ndarray) -> str | None:
    """With a balancer: what of the release would run into the tool itself
    with the tool at `tool_pose`, or None. Let go, the cable straightens
    onto T -> B; where that line runs through the tool (a tail pointing
    away from the balancer), no release can leave the cable clear, whatever
    the hand does."""
    if cell.cable_mode != "balancer":
        return None
    robot, scene = cell.robot, cell.scene
    scene.move_object(TOOL_OBJECT, tool_pose)
    scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT])
    try:
        pairs = scene.state_collisions({a: robot.home(a) for a in robot.arms}, cell.straight_cable(tool_pose[None])[0])
    finally:
        scene.set_cable(radius=cell.cable_radius)
        scene.move_object(TOOL_OBJECT, task.initial_tool_pose)
    if any(set(p) == {"cable", TOOL_OBJECT} for p in pairs):
        return "the cable let go would straighten through the tool"
    return None


def slider_on_cable(cell: WorkCell, tool_pose: np.ndarray, length: float) -> np.ndarray:
    """The slider `length` from T along the straight cable T -> anchor, its
    hole (z) along the cable."""
    tail = cell.tail_world(tool_pose)
    d = cell.anchor - tail
    d /= np.linalg.norm(d)
    return frame_along(tail + length * d, d)


def released_slider_pose(cell: WorkCell, tool_pose: np.ndarray, held_pose: np.ndarray) -> np.ndarray:
    """Where the released slider ends up: it clamps the cable, and the
    balancer pulls the cable straight, so the slider sits on T -> anchor at
    the cable length it clamped from T, its hole along the cable. With a
    fixed end nothing pulls it: it stays where it was held."""
    if cell.cable_mode == "fixed":
        return held_pose
    return slider_on_cable(cell, tool_pose, np.linalg.norm(held_pose[:3, 3] - cell.tail_world(tool_pose)))


def released_cable(cell: WorkCell, tool_pose: np.ndarray, slider_position: np.ndarray) -> np.ndarray:
    """(K, 3) the cable T -> S -> anchor with the slider clamped at
    `slider_position` (with a balancer that lies on T -> B)."""
    return cell.cables_through(cell.tail_world(tool_pose), slider_position)[0]


def straightening(cell, final_pose, held_pose) -> list[np.ndarray]:
    """Slider poses after the release, in steps small enough for A_cc to
    follow (5 degrees of cable direction at T at most): with a balancer the
    cable straightens onto T -> B; with a fixed end nothing moves. The
    clamped slider keeps its length of cable from T, which the balancer
    keeps taut: it swings on the arc about T, not along the chord (which
    would cut past the tail, through the tool, on a wide swing)."""
    if cell.cable_mode == "fixed":
        return []
    released = released_slider_pose(cell, final_pose, held_pose)
    tail = cell.tail_world(final_pose)
    held_s, free_s = held_pose[:3, 3], released[:3, 3]
    a, b = held_s - tail, free_s - tail
    turn = np.arccos(np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0, 1.0))
    poses = []
    for t in np.linspace(0.0, 1.0, max(1, int(np.ceil(turn / np.radians(5.0)))) + 1)[1:]:
        pose = released.copy()
        if 1e-9 < turn < np.pi - 1e-6:
            direction = (np.sin((1 - t) * turn) * a / np.linalg.norm(a) + np.sin(t * turn) * b / np.linalg.norm(b)) \
                / np.sin(turn)
            pose[:3, 3] = tail + ((1 - t) * np.linalg.norm(a) + t * np.linalg.norm(b)) * direction
        else:
            pose[:3, 3] = (1 - t) * held_s + t * free_s
        poses.append(pose)
    return poses


def retreat(tcp, distance, sideways):
    """The TCP moved `distance` away from a grasp: back along its approach
    (TCP -z), turned by `sideways` towards TCP +x. Open jaws slide off the
    object along any direction in that plane; TCP y would push a finger
    into it."""
    step = np.eye(4)
    step[:3, 3] = distance * np.array([np.sin(sideways), 0.0, -np.cos(sideways)])
    return tcp @ step


def _retreats_away_from(held_tcp, slide) -> list[tuple[int, tuple[float, int]]]:
    """The (index, (sideways, factor)) ways off the slider in the order they
    are tried. The let-go slider starts sliding onto the straightening cable
    at once, while the hand is still backing off, so where it slides
    (`slide`, world) the ways that move the hand against that direction or
    across it come first: the slider and the cable then leave the hand
    rather than follow it. Without a slide (fixed end, or a slider already on
    T -> B) the approach's own line comes first. The index keeps each way's
    planning seeds whatever the order."""
    ways = list(enumerate(itertools.product(RETREAT_ANGLES, (1, 2, 3))))
    length = np.linalg.norm(slide)
    if length < SLIDE_ORDERS_RETREATS:
        return ways
    towards = slide / length

    def along_slide(way):
        (sideways, _factor) = way[1]
        direction = held_tcp[:3, :3] @ np.array([np.sin(sideways), 0.0, -np.cos(sideways)])
        return round(float(direction @ towards), 1)

    return sorted(ways, key=along_slide)


def _final_cable_links(cell, arm, slider_arm, tool_in_tcp, q_tool, slider_position, alpha_s=None) -> list[str]:
    """Robot links the cable left at the last goal touches (cable arm at
    home, the tool in the scene held as `tool_in_tcp`), with RELEASE_MARGIN
    of room: the straightened cable T -> B with a balancer; with a fixed end
    T -> S -> F from `slider_position`, or, before the slider's place is
    known, from `alpha_s` along υ (where the CMMS puts it first)."""
    robot = cell.robot
    tool_pose = robot.fk(arm, q_tool) @ tool_in_tcp
    if cell.cable_mode == "fixed":
        if slider_position is None:
            slider_position = cell.tail_world(tool_pose) + alpha_s * (tool_pose[:3, :3] @ cell.tool.tail_normal)
        cable = released_cable(cell, tool_pose, slider_position)
    else:
        cable = cell.straight_cable(tool_pose[None])[0]
    q = arms_at(robot, arm, q_tool, robot.home(slider_arm))
    return robot_links_touched(cell, q, cable, margin=RELEASE_MARGIN)


def _release_problems(cell, task, arm, slider_arm, tool_in_tcp, q_tool, alpha_s) -> list[str]:
    """What the release at the last goal would leave on the robot: the links
    its cable touches (_final_cable_links) and, with a balancer, those the
    let-go slider meets as it swings from Eq. 5's place (alpha_s along υ)
    onto T -> B (the slider back at rest after)."""
    touched = _final_cable_links(cell, arm, slider_arm, tool_in_tcp, q_tool, None, alpha_s)
    if cell.cable_mode == "fixed":
        return touched
    robot, scene = cell.robot, cell.scene
    tool_pose = robot.fk(arm, q_tool) @ tool_in_tcp
    tail, normal = cell.tail_world(tool_pose), tool_pose[:3, :3] @ cell.tool.tail_normal
    q = arms_at(robot, arm, q_tool, robot.home(slider_arm))
    links, under = set(robot.link_names), set()
    try:
        for pose in straightening(cell, tool_pose, frame_along(tail + alpha_s * normal, normal)):
            scene.move_object(SLIDER_OBJECT, pose)
            under |= {n for pair in scene.state_collisions(q) if SLIDER_OBJECT in pair for n in pair if n in links}
    finally:
        scene.move_object(SLIDER_OBJECT, frame_along(task.slider_rest_position(), task.slider_rest_direction()))
    return touched + [f"{n} (in the let-go slider's way)" for n in sorted(under)]


def other_branches(cell, arm, slider_arm, q_last, clock, rng_seed: int = 0):
    """Other IK solutions of the tool arm's TCP pose at `q_last`, each new
    one (not within 0.01 rad of one seen) and valid with the cable arm at
    home, as BRANCH_SEEDS random restarts find them; the scene must hold
    the tool as the states do whenever the next one is asked for."""
    robot = cell.robot
    tcp = robot.fk(arm, q_last)
    lo, hi = robot.limits(arm)
    rng = np.random.default_rng(rng_seed)
    seen = [q_last]
    for k in range(BRANCH_SEEDS):
        q = robot.ik(arm, tcp, seed=rng.uniform(lo, hi), rng_seed=k)
        clock.count("ik_calls")
        if q is None or any(np.abs(q - s).max() < 1e-2 for s in seen):
            continue
        seen.append(q)
        if cell.scene.state_valid(arms_at(robot, arm, q, robot.home(slider_arm))):
            yield q


def clear_last_goal(cell, task, arm, slider_arm, tool_in_tcp, q_goals, alpha_s, clock) -> tuple[np.ndarray, list[str]]:
    """The goal configurations with the last one replaced, where needed, by
    another IK solution of the same goal pose whose release leaves the
    cable and the let-go slider clear of the robot (the tool arm then ends
    the OMMS in that branch, the goal pose kept). Returns (q_goals, []) when
    one is clear, else (q_goals unchanged, the links the release meets)."""
    scene = cell.scene
    q_last = q_goals[-1]
    scene.attach(TOOL_OBJECT, arm, tool_in_tcp)
    try:
        touched = _release_problems(cell, task, arm, slider_arm, tool_in_tcp, q_last, alpha_s)
        if not touched:
            return q_goals, []
        for q in other_branches(cell, arm, slider_arm, q_last, clock):
            if not _release_problems(cell, task, arm, slider_arm, tool_in_tcp, q, alpha_s):
                out = np.array(q_goals, copy=True)
                out[-1] = q
                return out, []
        return q_goals, touched
    finally:
        scene.detach(TOOL_OBJECT)
        scene.move_object(TOOL_OBJECT, task.initial_tool_pose)


def _sliding_clear(cell, arm, q_tool, q_back, final_pose, sliding) -> list[str]:
    """What the hand at q_back meets while the slider slides onto the
    straightening cable: the slider, or the cable itself."""
    robot, scene = cell.robot, cell.scene
    q = arms_at(robot, arm, q_tool, q_back)
    tail = cell.tail_world(final_pose)
    scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT])
    try:
        for pose in sliding:
            scene.move_object(SLIDER_OBJECT, pose)
            pairs = scene.state_collisions(q, cell.cables_through(tail, pose[:3, 3])[0])
            if pairs:
                return ["-".join(p) for p in pairs]
    finally:
        scene.set_cable(radius=cell.cable_radius)
    return []


def _plan_around(cell, task, slider_arm, q_from, q_to, q_tool, cable, slider_pose, seed, clock, what):
    scene = cell.scene
    scene.move_object(SLIDER_OBJECT, slider_pose)
    with cable_as_obstacle(cell, cable, slider_arm, slider_pose):
        try:
            return plan_motion(cell, slider_arm, q_from, q_to, q_tool, seed, task, clock)
        except PlanningError as exc:
            raise PlanningError(f"{what}: {exc}") from None


def _back_off(cell, task, slider_arm, q_held, q_back, q_tool, cable, held_pose, seed, clock):
    """The open hand's way off the slider. It starts on the cable it guided
    (the palm may rest on it), so it is planned without the cable and every
    state after the first is then checked against it."""
    robot, scene = cell.robot, cell.scene
    scene.move_object(SLIDER_OBJECT, held_pose)
    path = plan_motion(cell, slider_arm, q_held, q_back, q_tool, seed, task, clock)
    rows = np.asarray(path)[1:]
    scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT])
    try:
        _, pairs = scene.check_states(arms_at(robot, slider_arm, rows, np.repeat(q_tool[None], len(rows), axis=0)),
                                      np.repeat(cable[None], len(rows), axis=0))
    finally:
        scene.set_cable(radius=cell.cable_radius)
    clock.count("collision_checks", len(rows))
    for i, ps in enumerate(pairs):
        if ps:
            raise PlanningError(f"backing off from the slider, step {i + 1} meets {'-'.join(ps[0])}")
    return path


def plan_release(cell, task, arm, slider_arm, grasp, synced, slider_in_tcp, clock) -> Release:
    """Open and back off from the slider where the path ends (then home);
    the slider stays clamped on the cable. The cable left behind must be
    clear of the robot. With a balancer the cable then straightens and the
    slider slides with it: the hand backs off far enough (1, 2 or 3
    approach distances) to stay clear of both, along its approach or, where
    that line meets the sliding slider or the cable, turned 45 or 90
    degrees sideways (RETREAT_ANGLES). Both motions of the cable arm are
    planned around the cable as it lies then. With a fixed end, where the
    cable left at the path's end would touch the robot, or the hand finds
    no way off the slider there, the hand first carries the slider to a
    clamp position that is clear (clamp.py) and lets it go there."""
    robot, scene = cell.robot, cell.scene
    q_last = synced.q[slider_arm][-1]
    q_tool = synced.q[arm][-1]
    held_pose = robot.fk(slider_arm, q_last) @ slider_in_tcp
    scene.attach(TOOL_OBJECT, arm, grasp.tool_in_tcp)
    try:
        touched = _final_cable_links(cell, arm, slider_arm, grasp.tool_in_tcp, q_tool, held_pose[:3, 3])
    finally:
        scene.detach(TOOL_OBJECT)
        scene.move_object(TOOL_OBJECT, task.initial_tool_pose)
    if touched and cell.cable_mode != "fixed":
        raise PlanningError(f"the cable released at the last goal lies on the robot ({', '.join(touched)})")
    reasons = []
    if cell.cable_mode != "fixed":
        release = _guided(cell, task, arm, slider_arm, grasp, synced, slider_in_tcp, clock, reasons)
        if release is not None:
            return release
    if not touched:
        release = _let_go(cell, task, arm, slider_arm, grasp, q_last, q_tool, held_pose, clock, reasons)
        if release is not None or cell.cable_mode != "fixed":
            return _or_fail(release, reasons)
    # A fixed end's cable stays where it is let go: let it go elsewhere.
    for carry, pose in clear_clamps(cell, task, arm, slider_arm, grasp, synced, slider_in_tcp, clock):
        release = _let_go(cell, task, arm, slider_arm, grasp, carry[-1], q_tool, pose, clock, reasons, carry)
        if release is not None:
            return release
    return _or_fail(None, reasons)


def _guided(cell, task, arm, slider_arm, grasp, synced, slider_in_tcp, clock, reasons):
    """With a balancer and a slider held far from T -> B: the hand carries
    it most of the way there first (guided_positions) and lets go; None
    where no such carry works (the slider is then let go where it is)."""
    robot = cell.robot
    q_tool = synced.q[arm][-1]
    final_pose = robot.fk(arm, q_tool) @ grasp.tool_in_tcp
    held_pose = robot.fk(slider_arm, synced.q[slider_arm][-1]) @ slider_in_tcp
    positions = guided_positions(held_pose[:3, 3], released_slider_pose(cell, final_pose, held_pose)[:3, 3])
    if not positions:
        return None
    try:
        for carry, pose in clear_clamps(cell, task, arm, slider_arm, grasp, synced, slider_in_tcp, clock, positions):
            release = _let_go(cell, task, arm, slider_arm, grasp, carry[-1], q_tool, pose, clock, reasons, carry)
            if release is not None:
                return release
    except TimeBudgetSpent:
        raise
    except PlanningError:
        pass
    return None


def _or_fail(release, reasons) -> Release:
    if release is not None:
        return release
    raise PlanningError("no way off the released slider: " + ("; ".join(list(dict.fromkeys(reasons))[:3]) if reasons else
                                                              "no IK solution to back off from the slider at the end"))


def _let_go(cell, task, arm, slider_arm, grasp, q_last, q_tool, held_pose, clock, reasons, carry=None):
    """The first way off the slider let go at `held_pose` (the cable arm at
    q_last) that leaves hand, slider and cable clear, as a Release; None,
    with what went wrong added to `reasons`, when there is none."""
    robot, scene = cell.robot, cell.scene
    final_pose = robot.fk(arm, q_tool) @ grasp.tool_in_tcp
    released = released_slider_pose(cell, final_pose, held_pose)
    sliding = straightening(cell, final_pose, held_pose)
    held_cable = released_cable(cell, final_pose, held_pose[:3, 3])
    final_cable = released_cable(cell, final_pose, released[:3, 3])
    distance = task.planner.get("approach_distance", PRE_GRASP_DISTANCE)
    if carry is None:
        carry = np.zeros((0, robot.dof(slider_arm)))
    scene.attach(TOOL_OBJECT, arm, grasp.tool_in_tcp)
    held_tcp = robot.fk(slider_arm, q_last)
    try:
        for n, (sideways, factor) in _retreats_away_from(held_tcp, released[:3, 3] - held_pose[:3, 3]):
            q_back = robot.ik(slider_arm, retreat(held_tcp, factor * distance, sideways), seed=q_last)
            clock.count("ik_calls")
            if q_back is None:
                continue
            met = _sliding_clear(cell, arm, q_tool, q_back, final_pose, sliding)
            clock.count("collision_checks", len(sliding))
            if met:
                reasons.append(f"backed off {np.degrees(sideways):.0f} deg sideways the hand meets {met[0]}")
                continue
            try:
                back = _back_off(cell, task, slider_arm, q_last, q_back, q_tool, held_cable, held_pose,
                                 derive_seed(task.seed, 900 + 2 * n), clock)
                home = _plan_around(cell, task, slider_arm, q_back, robot.home(slider_arm), q_tool, final_cable,
                                    released, derive_seed(task.seed, 901 + 2 * n), clock,
                                    "going home past the released cable")
            except TimeBudgetSpent:
                raise
            except PlanningError as exc:
                reasons.append(str(exc))
                continue
            return Release(q_last, q_back, q_tool, back, home, held_pose, carry)
    finally:
        scene.detach(TOOL_OBJECT)
        scene.move_object(TOOL_OBJECT, task.initial_tool_pose)
    return None
