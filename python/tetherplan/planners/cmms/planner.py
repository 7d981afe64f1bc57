"""The paper's planner "omms+cmms" (O+C, SPEC §6): the
tool-holding arm follows an OMMS while the other arm holds the cable slider
so that the cable leaves the tail straight behind the tool.

Sequence: the cable arm takes the slider where it rests on the cable; the
tool arm picks the tool (the slider held still meanwhile); both arms move
together through the goals, the slider placed by the CMMS stages
(candidates.py, connect.py; with a balancer, within bounds on the cable's
turn at the slider and on the slider's hole off the cable where they can
be kept: _held_slider_motion); the cable arm releases the slider at the end
(release.py: it clamps the cable there) and goes home, or, where the
cable let go at the last goal would straighten through the tool itself,
keeps holding it (the summary's slider_held_at_end); assemble.py puts
the pieces' states together. If the CMMS fails for an
OMMS, alpha_s is reduced by 20% and tried once more, then the next common
grasp of the tool is tried, a bounded number of times, and every failure is
reported.

With a fixed cable end (balancer-less, SPEC §6.4) the cable beyond the
slider is modelled as a catenary of the remaining length (or straight, the
paper's model) and checked against obstacles like the rest; the slider may
be raised to carry it over them, and once released it stays where it was
held (nothing pulls the cable straight)."""

from __future__ import annotations

from dataclasses import replace
from itertools import islice

import numpy as np

from ...cable.carried import CARRIED_MODELS, carry_states
from ...errors import PlanningError, TimeBudgetSpent
from ...grasps.database import grasp_database
from ..cell import SLIDER_OBJECT, TOOL_OBJECT, WorkCell
from ..invariants import cable_obstacle_contacts, cable_robot_contacts, checked
from ..measure import measure_acc, record_collisions
from ..omms import (
    PRE_GRASP_DISTANCE,
    back_off,
    clear_at_poses,
    common_grasps,
    plan_motion,
    plan_pick,
)
from ..seeds import derive_seed
from ..sequence import arms_at, holding_arm, other_arm, segments_to_states, tool_held
from ..types import Plan, StageClock
from .assemble import CmmsMotion, assemble
from .candidates import ranked_slider_grasps, slider_candidates, turned_grasp
from .connect import UnbridgedStretch, connect
from .omms_room import (
    cable_room_at_goals,
    plan_omms_with_room_behind_the_tail,
    room_directions,
    slider_rest_pose,
    steep_room,
    without_resting_slider,
)
from .last_goal import holdable_last_goal, holdable_with_the_tool_free
from .release import clear_last_goal, plan_release, release_meets_the_tool

MAX_OMMS_TRIES = 4       # common tool grasps whose OMMS is planned and the CMMS tried on it
# Common tool grasps looked at. Most that fail do so at once (no IK for the
# pre-grasp, an approach into the chest: tens of ms each), and on random
# tasks the first 16 of a grasp ordering all failed so where a later one
# planned; the time budget, not this, bounds a long search.
MAX_TOOL_GRASPS_SEEN = 64
RELEASE_JUDGED = 16  # tool grasps whose released cable is judged clear before the rest are taken unjudged
HOLD_JUDGED = 24     # tool grasps judged for a slider hold at the last goal before the rest are taken unjudged
SLIDER_GRASPS_TRIED = 3  # best-ranked slider grasps tried per OMMS and alpha_s
FIXED_END_LIFTS = (0.05, 0.10, 0.20)  # m, slider raises tried with a fixed cable end
CLEAR_OF_TAIL = 0.08     # m from the tail point along the tool, for tool grasps tried first


class OmmsNotPlanned(PlanningError):
    """The tool arm's own motion for a tool grasp could not be planned."""


class NoSliderMotion(PlanningError):
    """No slider grasp tried gave a slider motion along the tool's path;
    `unbridged`: a stretch of the path no timed bridge crossed was among
    the reasons."""

    def __init__(self, reason: str, unbridged: bool):
        super().__init__(reason)
        self.unbridged = unbridged


def slider_pick(cell, task, slider_arm, tcp_in_slider, rest, clock, seed):
    """Home -> pre-grasp -> grasp of the resting slider with one slider grasp
    (any turn about the cable); the other arm at home. Returns (segments in
    (arm, path) form, q at the grasp, the grasp variant used)."""
    robot = cell.robot
    variants = turned_grasp(tcp_in_slider)
    q = robot.ik_batch(slider_arm, rest @ variants, seeds=robot.home(slider_arm))
    clock.count("ik_calls", len(variants))
    q_other = robot.home(other_arm(robot, slider_arm))
    distance = task.planner.get("approach_distance", PRE_GRASP_DISTANCE)
    order = np.argsort([np.inf if np.isnan(r).any() else np.abs(r - robot.home(slider_arm)).sum() for r in q])
    for v in order:
        if np.isnan(q[v]).any():
            break
        q_pre = robot.ik(slider_arm, back_off(rest @ variants[v], distance), seed=q[v])
        clock.count("ik_calls")
        if q_pre is None:
            continue
        try:
            with tool_held(cell, None, False, task.initial_tool_pose):
                to_pre = plan_motion(cell, slider_arm, robot.home(slider_arm), q_pre, q_other, derive_seed(seed, 0), task, clock)
                in_ = plan_motion(cell, slider_arm, q_pre, q[v], q_other, derive_seed(seed, 1), task, clock)
        except PlanningError:
            continue
        if _approach_meets_the_cable(cell, task, slider_arm, np.vstack([to_pre, in_[:-1]]), rest):
            clock.count("slider_approaches_onto_the_cable")
            continue
        return to_pre, in_, q[v], q_pre
    raise PlanningError("the cable arm cannot reach the resting slider with this slider grasp")


def _approach_meets_the_cable(cell, task, slider_arm, path, rest) -> bool:
    """Does the cable hand, on its way to the resting slider (the grasp
    itself left out: there it holds the slider), touch the cable that runs
    through it? The plan's states are judged the same way: only the slider
    may touch the cable before the hand holds it."""
    robot, scene = cell.robot, cell.scene
    cable = cell.cables_through(cell.tail_world(task.initial_tool_pose), rest[:3, 3])[0]
    q_other = robot.home(other_arm(robot, slider_arm))
    scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT])
    try:
        with tool_held(cell, None, False, task.initial_tool_pose):
            ok, _ = scene.check_states(arms_at(robot, slider_arm, path, np.repeat(q_other[None], len(path), axis=0)),
                                       np.repeat(cable[None], len(path), axis=0))
    finally:
        scene.set_cable(radius=cell.cable_radius)
    return not np.all(ok)


def _try_omms(cell, task, arm, slider_arm, k, q_goals, alpha_s, clock, seed, room=None, hold_at_end=False,
              steep=False, held_fallback: list | None = None):
    """One OMMS (tool grasp k) with the CMMS on top; PlanningError if not.
    `hold_at_end`: no release (the cable arm keeps the slider). `steep`:
    the slider's placements include the steep tilts. `held_fallback`: where
    no release leaves the cable clear, the first such motion with the cable
    arm keeping the slider at the end is put there (states, uses), for the
    planner to fall back on when nothing releases."""
    robot, scene = cell.robot, cell.scene
    rest = slider_rest_pose(cell, task)
    try:
        segments = plan_omms_with_room_behind_the_tail(cell, task, arm, clock, k, q_goals, alpha_s,
                                                       derive_seed(seed, 0), room)
    except PlanningError as exc:
        raise OmmsNotPlanned(str(exc)) from None
    omms_states, uses = segments_to_states(cell, segments, task.initial_tool_pose)
    held = [s for s in omms_states if s.grasp is not None]
    grasp = uses[0]
    database = grasp_database(cell.slider, robot, slider_arm)
    threshold = np.radians(task.planner["threshold_deg"])
    clearance = task.planner.get("slider_clearance", 0.05)
    # A fixed end's slack cable may lie across an obstacle: raising the
    # slider shortens the slack and carries the cable over it.
    lifts = FIXED_END_LIFTS if cell.cable_mode == "fixed" else ()
    # Ranked as they are tried: where the first works, no other is judged.
    spent = []
    ranked = _timed(clock, "slider_grasp_ranking", lambda: scene.move_object(SLIDER_OBJECT, rest),
                    ranked_slider_grasps(cell, held, grasp, slider_arm, alpha_s=alpha_s, threshold=threshold,
                                         clearance=clearance, relaxed=True, lifts=lifts, steep=steep, clock=clock),
                    spent)
    failures, stretches = [], []
    for kept, g in islice(ranked, SLIDER_GRASPS_TRIED):
        if kept == 0:
            break
        try:
            to_pre, in_, q_rest, q_pre = slider_pick(cell, task, slider_arm, database.tcp_in_object[g], rest,
                                                      clock, derive_seed(seed, 10 + g))
            slider_in_tcp = np.linalg.inv(robot.fk(slider_arm, q_rest)) @ rest
            synced = _held_slider_motion(
                cell, task, held, grasp, slider_arm, g, rest, q_rest, slider_in_tcp, clock, seed,
                dict(alpha_s=alpha_s, threshold=threshold, clearance=clearance, relaxed=True, lifts=lifts,
                     steep=steep))
            # The tool pick again, now with the cable arm holding the slider at rest.
            scene.attach(SLIDER_OBJECT, slider_arm, slider_in_tcp,
                         list(robot.gripper(slider_arm).finger_links + robot.gripper(slider_arm).body_links))
            try:
                pick = plan_pick(cell, task, arm, k, q_goals[0], q_rest, derive_seed(seed, 30 + g), clock)
            finally:
                scene.detach(SLIDER_OBJECT, arms_at(robot, slider_arm, q_rest, robot.home(arm)))
                scene.move_object(SLIDER_OBJECT, rest)
            if hold_at_end:
                release = None
            else:
                try:
                    release = plan_release(cell, task, arm, slider_arm, grasp, synced, slider_in_tcp, clock)
                except TimeBudgetSpent:
                    raise
                except PlanningError:
                    if held_fallback is not None and not held_fallback:
                        motion = CmmsMotion(arm, slider_arm, grasp, rest, slider_in_tcp, [to_pre, in_], q_rest,
                                            pick, synced, None)
                        states, touching = _assembled(cell, task, motion, uses, clock)
                        if not touching:
                            held_fallback.append((states, uses))
                    raise
        except UnbridgedStretch as exc:
            failures.append(f"slider grasp {g}: {exc}")
            scene.move_object(SLIDER_OBJECT, rest)
            # A stretch that defeats two slider grasps is the tool's path,
            # not the grasp: the next OMMS is likelier to get past it.
            if any(exc.overlaps(s) for s in stretches):
                break
            stretches.append(exc)
            continue
        except PlanningError as exc:
            failures.append(f"slider grasp {g}: {exc}")
            scene.move_object(SLIDER_OBJECT, rest)
            continue
        motion = CmmsMotion(arm, slider_arm, grasp, rest, slider_in_tcp, [to_pre, in_], q_rest, pick, synced,
                            release)
        states, touching = _assembled(cell, task, motion, uses, clock)
        if release is not None and held_fallback is not None and not held_fallback and _carried(cell):
            # Carried through the plan, a let-go slider falls with the cable
            # and may wind it round the tool (A_cc is judged later): the
            # same motion with the slider kept is the fallback.
            kept, kept_touching = _assembled(cell, task, replace(motion, release=None), uses, clock)
            if not kept_touching:
                held_fallback.append((kept, uses))
        if touching:
            failures.append(f"slider grasp {g}: {touching}")
            scene.move_object(SLIDER_OBJECT, rest)
            continue
        return states, uses
    raise NoSliderMotion("; ".join(failures + spent) or "no slider grasp ranked holds the slider at the end of "
                         "the path (the last goal) and along it", unbridged=bool(stretches))


def _held_slider_motion(cell, task, held, grasp, slider_arm, g, rest, q_rest, slider_in_tcp, clock, seed,
                        options):
    """The slider arm's motion with slider grasp g along the held states,
    within each of the cell's bounds at the slider in turn (tightest
    first), else within none: where a balancer pulls the cable taut, the
    cable rounds a sharp turn at the slider or a bore held across it."""
    for bounds in cell.held_slider_bounds:
        cell.slider_bounds = bounds
        try:
            return _slider_motion(cell, task, held, grasp, slider_arm, g, rest, q_rest, slider_in_tcp, clock, seed,
                                  options)
        except TimeBudgetSpent:
            raise
        except PlanningError:
            clock.count("slider_bounds_loosened")
        finally:
            cell.slider_bounds = None
    return _slider_motion(cell, task, held, grasp, slider_arm, g, rest, q_rest, slider_in_tcp, clock, seed, options)


def _slider_motion(cell, task, held, grasp, slider_arm, g, rest, q_rest, slider_in_tcp, clock, seed, options):
    """Slider grasp g's candidates along the held states, connected."""
    clock.require(f"the slider candidates of slider grasp {g}")
    with clock.stage("cmms_candidates"):
        candidates = slider_candidates(cell, held, grasp, slider_arm, slider_grasp=g, seed=q_rest,
                                       slider_in_tcp=slider_in_tcp, **options)
    cell.scene.move_object(SLIDER_OBJECT, rest)
    clock.count("ik_calls", candidates.ik_calls)
    clock.count("collision_checks", candidates.collision_checks)
    with clock.stage("cmms_connect"):
        return connect(cell, task, held, grasp, candidates, slider_arm, slider_in_tcp, q_rest, clock,
                       seed=derive_seed(seed, 20 + g), threshold=options["threshold"])


def _carried(cell) -> bool:
    """Whether the plan's cable is carried through it after assembly."""
    return cell.cable_mode == "fixed" and cell.slack_model in CARRIED_MODELS


def _assembled(cell, task, motion: CmmsMotion, uses, clock):
    """The plan's states from `motion`, their collisions recorded, and where
    the modelled cable touches the robot (or, carried through the whole
    plan, an obstacle, or carries a let-go slider into a collision):
    (states, the contacts told, empty when none)."""
    states = assemble(cell, task, motion)
    carried = _carried(cell)
    if carried:
        carry_states(cell, task, states)
    record_collisions(cell, states, uses[:1], task.initial_tool_pose, clock)
    touching = cable_robot_contacts(cell, states)
    if not touching and carried:
        # Laid along the whole plan, the cable may lie where no state's
        # own model put it.
        touching = cable_obstacle_contacts(cell, states)
    if not touching and carried:
        # A rope carries a let-go slider where the plan did not put it.
        hit = next((i for i, s in enumerate(states) if s.collisions), None)
        if hit is not None:
            touching = (f"carried through the plan, state {hit} ({states[hit].phase}) collides: "
                        f"{', '.join('-'.join(p) for p in states[hit].collisions)}")
    return states, touching


def _timed(clock, stage: str, after, items, spent: list):
    """`items` (an iterator), each one's making timed as `stage` and
    followed by `after()`; a spent time budget ends it, put in `spent` for
    the caller's reason (what was tried before it stays told)."""
    while True:
        try:
            with clock.stage(stage):
                item = next(items, None)
        except TimeBudgetSpent as exc:
            spent.append(str(exc))
            item = None
        finally:
            after()
        if item is None:
            return
        yield item


def _released_cable_clear_first(cell, task, arm, slider_arm, candidates, clock):
    """Tool grasps whose cable, once the slider is let go at the last goal,
    lies clear of the robot go first: the configuration at the last goal
    (another IK branch of it where that one leaves the cable on the arm)
    decides where the straightened cable runs."""
    clear, blocked, unjudged = [], [], []
    for k, q_goals in candidates:
        # Only as many as can be looked at are judged (each may search IK branches).
        if len(clear) >= RELEASE_JUDGED:
            unjudged.append((k, q_goals))
            continue
        q, touched = clear_last_goal(cell, task, arm, slider_arm, cell.grasps[arm].object_in_tcp[k], q_goals,
                                     task.planner["alpha_s"], clock)
        (blocked if touched else clear).append((k, q))
    clock.count("tool_grasps_with_the_released_cable_on_the_robot", len(blocked))
    return clear + unjudged + blocked


def rest_cable_blocked(cell: WorkCell, task) -> list[str]:
    """Obstacles (and the table) the modelled cable touches at the start,
    through the resting slider, both arms at home."""
    robot, scene = cell.robot, cell.scene
    cable = cell.cables_through(cell.tail_world(task.initial_tool_pose), task.slider_rest_position())[0]
    scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT, TOOL_OBJECT])
    try:
        pairs = scene.state_collisions({a: robot.home(a) for a in robot.arms}, cable)
    finally:
        scene.set_cable(radius=cell.cable_radius)
    links = set(robot.link_names)
    return sorted({name for pair in pairs if "cable" in pair for name in pair if name != "cable" and name not in links})


def _common_grasps_beside_the_resting_slider(cell: WorkCell, task, arm: str, poses, clock: StageClock):
    """The common tool grasps (omms.common_grasps) selected without the
    slider resting on the cable: it rests there only until the cable arm
    takes it, so at the goals it is in the cable hand, not above the start
    pose. Returns them with the set of those also clear of the resting
    slider at every pose (the ones a selection with it in place keeps); the
    tool arm's pick at the start is checked against the resting slider
    later."""
    with without_resting_slider(cell, task):
        candidates = common_grasps(cell, arm, poses, clock)
    with clock.stage("grasp_selection"):
        clear = clear_at_poses(cell, arm, candidates, task.initial_tool_pose, clock)
    return candidates, {k for (k, _), ok in zip(candidates, clear) if ok}


def _ordered_tool_grasps(cell: WorkCell, task, arm: str, slider_arm: str, candidates, clear_of_rest: set,
                         clock: StageClock, hold_at_end: bool = False):
    """The common tool grasps that can start beside the resting slider, in
    the order O+C tries them, and per grasp the tool-frame direction the
    cable has room in at every goal (None where it has none)."""
    robot, scene = cell.robot, cell.scene
    # The slider holds the cable straight out of the tail for alpha_s: a
    # hand that grips the tool close to the tail sits on that stretch, so
    # grasps at least CLEAR_OF_TAIL from it go first (then by OMMS order).
    frames = cell.grasps[arm].tcp_in_object
    from_tail = {k: float((frames[k][:3, 3] - cell.tool.tail) @ -cell.tool.tail_normal) for k, _ in candidates}
    candidates = sorted(candidates, key=lambda c: from_tail[c[0]] < CLEAR_OF_TAIL)
    # The tool arm grasps the tool while the slider rests on the cable just
    # above it: grasps whose arm would hit the resting slider cannot start.
    home_slider_arm = robot.home(slider_arm)
    with tool_held(cell, None, False, task.initial_tool_pose):
        clear = [c for c in candidates if scene.state_valid(arms_at(robot, arm, c[1][0], home_slider_arm))]
    clock.count("collision_checks", len(candidates))
    if not clear:
        raise PlanningError(f"all {len(candidates)} common tool grasps put the {arm} arm into the "
                            "slider resting on the cable above the tool")
    candidates = clear
    # Grasps whose goal configurations leave the cable room behind the tail
    # (T -> T + alpha_s υ -> balancer clear of the robot) go first: the
    # OMMS is planned with that room, which it cannot have at a goal
    # without it. Then those with room for the cable tilted off υ (a
    # relaxed placement), planned with the room along the tilt.
    rooms = {}
    if cell.cable_mode == "balancer":
        alpha_s = task.planner["alpha_s"]
        found = cable_room_at_goals(cell, arm, slider_arm, candidates, alpha_s, clock)
        directions = room_directions(cell, alpha_s)
        rooms = {c[0]: (None if i is None else directions[i]) for c, i in zip(candidates, found)}
        rank = {c[0]: 0 if i == 0 else (1 if i is not None else 2) for c, i in zip(candidates, found)}
        candidates = sorted(candidates, key=lambda c: rank[c[0]])
    # Grasps that would touch the resting slider at a goal are fine (it is
    # in the cable hand there) but go last, behind the rest in the same order.
    candidates = [c for c in candidates if c[0] in clear_of_rest] + \
                 [c for c in candidates if c[0] not in clear_of_rest]
    if not hold_at_end:
        candidates = _released_cable_clear_first(cell, task, arm, slider_arm, candidates, clock)
    # Where the last configuration (the release's choice among IK branches)
    # leaves the cable arm no hold, another branch may: the release then
    # judges its cable as it does any other.
    candidates, steep = _holdable_at_the_last_goal_first(cell, task, arm, slider_arm, candidates, clock)
    return candidates, rooms, steep


def _holdable_at_the_last_goal_first(cell, task, arm, slider_arm, candidates, clock):
    """The tool grasps at whose last goal the cable arm can hold the slider
    (last_goal.py), in their order, judged until MAX_OMMS_TRIES are found
    or HOLD_JUDGED are judged; then those not judged; and, for those held
    there only with the steep tilts, the direction T -> S (tool frame) of
    that hold. PlanningError, naming the goal, when none judged allows it:
    judging a grasp costs a fraction of a second, trying one its OMMS and
    the slider-grasp ranking (seconds), to the same end."""
    holdable, unjudged, judged, steep = [], [], 0, {}
    for n, (k, q_goals) in enumerate(candidates):
        if len(holdable) >= MAX_OMMS_TRIES or n >= HOLD_JUDGED:
            unjudged.append((k, q_goals))
            continue
        held = holdable_last_goal(cell, task, arm, slider_arm, k, q_goals, task.planner["alpha_s"], clock)
        judged += 1
        if held is not None:
            holdable.append((k, held[0]))
            if held[1]:
                steep[k] = held[2]
    clock.count("tool_grasps_with_no_slider_hold_at_the_last_goal", judged - len(holdable))
    if not holdable:
        raise PlanningError(f"at the last goal ({task.goals[-1][0]}) the cable arm can hold the slider (Eq. 5 "
                            f"or a relaxed placement, the cable clear) with none of the first {judged} of the "
                            f"{len(candidates)} common tool grasps, nor in another IK branch of the tool arm there")
    clock.count("tool_grasps_held_at_the_last_goal_only_with_steep_tilts", len(steep))
    # The straighter holds first.
    holdable = [c for c in holdable if c[0] not in steep] + [c for c in holdable if c[0] in steep]
    return holdable + unjudged, steep


def _acc_over_threshold(states, threshold: float) -> str | None:
    """Where the plan's A_cc first passes the threshold, for a person, or
    None when it never does."""
    acc = np.array([s.acc for s in states])
    if acc.size == 0 or acc.max() <= threshold + 1e-9:
        return None
    i = int(np.argmax(acc > threshold + 1e-9))
    return (f"A_cc passes {np.degrees(threshold):.0f} deg at state {i} (phase {states[i].phase}) and reaches "
            f"{np.degrees(acc.max()):.1f} deg at state {int(np.argmax(acc))}")


def _tool_grasps_to_try(cell: WorkCell, task, arm: str, slider_arm: str, clock: StageClock):
    """(the common tool grasps in the order O+C tries them, their rooms, the
    direction of the hold for those held at the last goal only with the
    steep tilts, whether the plan ends with the slider held); PlanningError
    where no tool grasp can work, saying why."""
    blocked = rest_cable_blocked(cell, task)
    if blocked:
        raise PlanningError(f"the cable through the resting slider already touches {', '.join(blocked)} at the "
                            "start; no slider motion can start from there")
    # Where the cable arm could not hold the slider at the last goal even
    # with the tool standing there alone, no tool grasp can help.
    free, reasons = holdable_with_the_tool_free(cell, task, arm, slider_arm, clock)
    if not free:
        why = ", ".join(f"{r}: {n}" for r, n in reasons.items())
        raise PlanningError(f"at the last goal ({task.goals[-1][0]}) the cable arm cannot hold the slider behind "
                            "the tail (Eq. 5 or a relaxed placement) whatever grasp the tool arm uses, even with the "
                            f"tool standing there alone and the tool arm out of the way ({why} of the slider grasps "
                            "tried)")
    poses = [("start", task.initial_tool_pose)] + [(name, pose) for name, pose in task.goals]
    candidates, clear_of_rest = _common_grasps_beside_the_resting_slider(cell, task, arm, poses, clock)
    # A last goal whose straightened cable would run through the tool
    # leaves no release that is clear: the cable arm then keeps the slider
    # at the end, the cable still held behind the tail (the summary says so).
    hold_at_end = release_meets_the_tool(cell, task, task.goals[-1][1]) is not None
    if hold_at_end:
        clock.count("slider_held_at_the_end")
    candidates, rooms, steep = _ordered_tool_grasps(cell, task, arm, slider_arm, candidates, clear_of_rest, clock,
                                                    hold_at_end)
    return candidates, rooms, steep, hold_at_end


def plan_cmms(cell: WorkCell, task, clock: StageClock | None = None) -> Plan:
    clock = clock or StageClock()
    robot, scene = cell.robot, cell.scene
    arm = holding_arm(robot, task)
    slider_arm = other_arm(robot, arm)
    if SLIDER_OBJECT not in scene.objects:
        scene.add_object(SLIDER_OBJECT, cell.slider.shapes, slider_rest_pose(cell, task), offsets=cell.slider.offsets)
    try:
        candidates, rooms, steep, hold_at_end = _tool_grasps_to_try(cell, task, arm, slider_arm, clock)
    except PlanningError as exc:
        return Plan("omms+cmms", False, clock.explain(str(exc)), [], [], clock.seconds, clock.counts)
    failures = []
    held_fallback = []   # a motion whose every release met the robot, the slider kept at the end
    alpha = task.planner["alpha_s"]
    tried = seen = 0
    unplanned = []  # tool grasps whose own motion could not be planned: quick, and told apart
    for attempt, (k, q_goals) in enumerate(candidates[:MAX_TOOL_GRASPS_SEEN]):
        if tried == MAX_OMMS_TRIES or clock.remaining() <= 0:
            break
        seen += 1
        # alpha_s, the steep tilts, the seed's index: a stretch no slider
        # motion crossed is tried once more with the steep tilts, which may
        # hold the slider on the far side of what blocked it.
        steep_k = k in steep or steep_room(cell, rooms.get(k))
        # Held at the last goal only on a steep tilt, the OMMS keeps its room
        # along that one hold: a slider held on another side until then must
        # cross round the tail there, which no timed bridge did (random0_18).
        room = steep[k] if k in steep else rooms.get(k)
        tries = [(alpha, steep_k, 0), (0.8 * alpha, steep_k, 1)]
        for alpha_s, steep_tilts, index in tries:
            try:
                states, uses = _try_omms(cell, task, arm, slider_arm, k, q_goals, alpha_s, clock,
                                         derive_seed(task.seed, 300 + 10 * attempt + index),
                                         room=room, hold_at_end=hold_at_end, steep=steep_tilts,
                                         held_fallback=held_fallback)
            except OmmsNotPlanned as exc:
                # Neither alpha_s helps a tool motion that cannot be planned
                # (the tail room falls back to the plain OMMS): next grasp.
                unplanned.append(f"tool grasp {k}: {exc}")
                break
            except PlanningError as exc:
                failures.append(f"tool grasp {k}, alpha_s {alpha_s:.3f}{', steep tilts' if steep_tilts else ''}: "
                                f"{exc}")
                clock.count("cmms_retries")
                tried += index == 0
                if getattr(exc, "unbridged", False) and not any(t[1] for t in tries):
                    tries.append((alpha, True, 2))
                continue
            grasps = uses[:1]
            measure_acc(cell, states, grasps, clock)
            scene.move_object(SLIDER_OBJECT, slider_rest_pose(cell, task))
            over = _acc_over_threshold(states, np.radians(task.planner["threshold_deg"]))
            if over:
                # The CMMS bounds A_cc while the slider is held; the release
                # and the cable arm's way home can still wind the cable.
                failures.append(f"tool grasp {k}, alpha_s {alpha_s:.3f}: {over}")
                clock.count("cmms_retries")
                tried += index == 0
                continue
            return checked(cell, task, Plan("omms+cmms", True, None, states, grasps, clock.seconds, clock.counts),
                           cable_clear=True)
    if held_fallback:
        # No release left the cable clear: the cable arm keeps the slider,
        # the cable still held behind the tail (the summary's counts say so).
        states, uses = held_fallback[0]
        grasps = uses[:1]
        measure_acc(cell, states, grasps, clock)
        scene.move_object(SLIDER_OBJECT, slider_rest_pose(cell, task))
        if not _acc_over_threshold(states, np.radians(task.planner["threshold_deg"])):
            clock.count("slider_held_at_the_end")
            return checked(cell, task, Plan("omms+cmms", True, None, states, grasps, clock.seconds, clock.counts),
                           cable_clear=True)
    # Each attempt's own reason says what stopped it (an IK, a motion, a
    # slider placement, A_cc); the summary line claims none of them. The
    # CMMS attempts come first: they are where the time went.
    shown = failures[:8] + unplanned[:max(2, 8 - len(failures))]
    more = len(failures) + len(unplanned) - len(shown)
    reason = (f"no O+C plan (A_cc within {task.planner['threshold_deg']} deg, the cable clear) with the first "
              f"{seen} of {len(candidates)} common tool grasps: " + " | ".join(shown)
              + (f" | and {more} more (of which {len(unplanned)} tool motions not planned)" if more > 0 else ""))
    return Plan("omms+cmms", False, clock.explain(reason), [], [], clock.seconds, clock.counts)
