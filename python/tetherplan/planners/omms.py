"""OMMS, the object manipulation motion sequence (SPEC §5; the paper's
baseline "O"): one arm grasps the hanging tool with a grasp that works at the
start pose and at every goal, then carries it through the goals in order.
The cable is ignored while planning; it is modelled straight T -> B and
measured (A_cc, contacts) afterwards."""

from __future__ import annotations

import numpy as np

from ..errors import PlanningError
from .cell import TOOL_OBJECT, WorkCell
from .invariants import checked
from .measure import measure_acc, record_collisions
from .seeds import derive_seed
from .sequence import (
    Holder,
    Segment,
    arms_at,
    holding_arm,
    other_arm,
    segments_to_states,
    tool_held,
)
from .types import Plan, StageClock

PRE_GRASP_DISTANCE = 0.08   # approach along the gripper axis (SPEC §5), unless the task says
MAX_GRASPS_TRIED = 5        # common grasps tried when a transfer cannot be planned
SELECTION_IK_ATTEMPTS = 20  # restarts per grasp and pose while looking for common grasps


def common_grasps(cell: WorkCell, arm: str, poses: list[tuple[str, np.ndarray]], clock: StageClock):
    """Grasps (indices into the arm's grasp set) that are IK-feasible and
    collision-free with the tool in the hand at every pose, with their IK
    solutions (P, dof), shortest total joint motion first. Raises
    PlanningError naming the pose that rules grasps out."""
    robot, scene = cell.robot, cell.scene
    grasps = cell.grasps[arm]
    q_other = robot.home(other_arm(robot, arm))
    frames = grasps.tcp_in_object
    # Pose by pose, only grasps still alive are solved, each seeded from its
    # solution at the previous pose so that one IK branch is followed.
    alive = np.arange(len(frames))
    q = np.full((len(poses), len(frames), robot.dof(arm)), np.nan)
    seeds = np.repeat(robot.home(arm)[None], len(frames), axis=0)
    for p_index, (name, pose) in enumerate(poses):
        with clock.stage("ik"):
            solved = robot.ik_batch(arm, pose @ frames[alive], seeds=seeds[alive],
                                    max_attempts=SELECTION_IK_ATTEMPTS)
        clock.count("ik_calls", len(alive))
        ok = ~np.isnan(solved).any(axis=1)
        if not ok.any():
            where = "the start pose" if p_index == 0 else f"goal {name}"
            survivors = "" if p_index == 0 else f" (of the {len(alive)} grasps that reach the poses before it)"
            raise PlanningError(f"the {arm} arm cannot reach {where} with any grasp{survivors}: "
                                "no IK solution within the joint limits")
        q[p_index, alive[ok]] = solved[ok]
        seeds[alive[ok]] = solved[ok]
        alive = alive[ok]
    feasible = alive
    kept = []
    with clock.stage("grasp_selection"):
        clear = clear_at_poses(cell, arm, [(k, q[:, k]) for k in feasible], poses[0][1], clock)
        for k, ok in zip(feasible, clear):
            if ok:
                path = np.vstack([robot.home(arm)[None], q[:, k]])
                kept.append((float(np.abs(np.diff(path, axis=0)).sum()), int(k), q[:, k]))
    if not kept:
        raise PlanningError(f"all {len(feasible)} grasps that reach every pose collide with the robot or the "
                            f"environment at some pose (tool in the {arm} hand)")
    kept.sort(key=lambda item: (item[0], item[1]))
    return [(k, qs) for _, k, qs in kept]


def clear_at_poses(cell: WorkCell, arm: str, candidates, tool_at_rest: np.ndarray, clock: StageClock) -> list[bool]:
    """Per (grasp, (P, dof) joints) candidate: is the `arm` holding the tool
    with that grasp collision-free at every one of its P configurations, the
    other arm at home? The tool is left free at `tool_at_rest`."""
    robot, scene = cell.robot, cell.scene
    q_other = robot.home(other_arm(robot, arm))
    out = []
    try:
        for k, q_poses in candidates:
            scene.attach(TOOL_OBJECT, arm, cell.grasps[arm].object_in_tcp[k])  # replaces the previous attachment
            ok, _ = scene.check_states(arms_at(robot, arm, q_poses, np.repeat(q_other[None], len(q_poses), axis=0)))
            clock.count("collision_checks", len(q_poses))
            out.append(bool(np.all(ok)))
    finally:
        if candidates:
            scene.detach(TOOL_OBJECT)
            scene.move_object(TOOL_OBJECT, tool_at_rest)
    return out


def plan_motion(cell, arm, start, goal, q_other, seed, task, clock, stage=None, tool_cable=None):
    """One arm motion; a failure names `stage` (e.g. "transfer to goal g2")."""
    clock.require(stage or f"a motion of the {arm} arm")
    clock.count("rrt_queries")  # failed queries count too
    try:
        with clock.stage("rrt"):
            path = cell.scene.plan_arm(arm, start, goal, q_other, seed=seed,
                                       time_limit=clock.limit(task.planner["time_limit"]),
                                       max_nodes=int(task.planner["rrt_nodes"]),
                                       resolution=task.planner["resolution"], tool_cable=tool_cable)
    except PlanningError as exc:
        if stage is None:
            raise
        raise PlanningError(f"{stage}: {exc}") from None
    return path


def back_off(frame, distance):
    """The TCP pose `distance` back along the approach (TCP z) from `frame`."""
    back = np.eye(4)
    back[2, 3] = -distance
    return frame @ back


def _pre_grasp(cell, arm, grasp_index, q_grasp, start_pose, distance):
    frame = start_pose @ cell.grasps[arm].tcp_in_object[grasp_index]
    return cell.robot.ik(arm, back_off(frame, distance), seed=q_grasp)


def plan_pick(cell: WorkCell, task, arm: str, grasp_index: int, q_grasp: np.ndarray, q_other: np.ndarray,
              seed: int, clock: StageClock, start_q=None) -> list[Segment]:
    """From `start_q` (home by default) to the pre-grasp pose and in to the
    grasp of the tool where it rests; the last, one-state segment is the
    grasp itself."""
    robot = cell.robot
    start_pose = task.initial_tool_pose
    distance = task.planner.get("approach_distance", PRE_GRASP_DISTANCE)
    q_pre = _pre_grasp(cell, arm, grasp_index, q_grasp, start_pose, distance)
    clock.count("ik_calls")
    if q_pre is None:
        raise PlanningError(f"no IK solution for the pre-grasp pose {distance} m behind grasp {grasp_index}")
    start_q = robot.home(arm) if start_q is None else start_q
    with tool_held(cell, None, False, start_pose):
        to_pre = plan_motion(cell, arm, start_q, q_pre, q_other, derive_seed(seed, 0), task, clock,
                       stage="approach to the pre-grasp of the tool")
        to_grasp = plan_motion(cell, arm, q_pre, q_grasp, q_other, derive_seed(seed, 1), task, clock,
                         stage="approach from the pre-grasp to the grasp")
    holder = Holder(arm, grasp_index)
    return [Segment("approach", arm, to_pre, q_other, None),
            Segment("approach", arm, to_grasp, q_other, None),
            Segment("grasp", arm, np.vstack([q_grasp, q_grasp]), q_other, holder)]


def plan_transfer(cell: WorkCell, task, holder: Holder, q_from, q_to, q_other, seed, clock,
                  stage: str = "transfer", tool_cable=None) -> Segment:
    """The holding arm from q_from to q_to, with the tool in the hand (and,
    when the cell has a tail stub, the cable behind the tool checked;
    `tool_cable`, Scene.plan_arm's, checks the cable so instead)."""
    if tool_cable is None and cell.tail_stub and cell.cable_mode == "balancer":
        # The straight stretch behind the tail and on up to the balancer.
        object_in_tcp = cell.grasps[holder.arm].object_in_tcp[holder.grasp]
        tool_cable = (object_in_tcp[:3, :3] @ cell.tool.tail + object_in_tcp[:3, 3],
                      object_in_tcp[:3, :3] @ cell.stub_direction(), cell.tail_stub, cell.anchor)
        if cell.tail_stub_bounds is not None:
            tool_cable += (np.zeros((0, 3)), *cell.tail_stub_bounds)
    with tool_held(cell, holder, False, task.initial_tool_pose):
        path = plan_motion(cell, holder.arm, q_from, q_to, q_other, seed, task, clock, stage=stage, tool_cable=tool_cable)
    return Segment("transfer", holder.arm, path, q_other, holder)


def plan_sequence(cell: WorkCell, task, arm: str, clock: StageClock, grasp_index: int, q_goals: np.ndarray,
                  seed: int) -> list[Segment]:
    """Home -> pre-grasp -> grasp -> the goals, for one common grasp."""
    q_other = cell.robot.home(other_arm(cell.robot, arm))
    segments = plan_pick(cell, task, arm, grasp_index, q_goals[0], q_other, seed, clock)
    holder = Holder(arm, grasp_index)
    for i in range(1, len(q_goals)):
        segments.append(plan_transfer(cell, task, holder, q_goals[i - 1], q_goals[i], q_other,
                                      derive_seed(seed, 1 + i), clock,
                                      stage=f"transfer to {'the first goal' if i == 1 else f'goal {i}'} "
                                            f"({task.goals[i - 1][0]})"))
    return segments


def plan_omms(cell: WorkCell, task, clock: StageClock | None = None) -> Plan:
    """The OMMS plan of a task, or a Plan with success False and the reason."""
    arm = holding_arm(cell.robot, task)
    clock = clock or StageClock()
    poses = [("start", task.initial_tool_pose)] + [(name, pose) for name, pose in task.goals]
    try:
        candidates = common_grasps(cell, arm, poses, clock)
    except PlanningError as exc:
        return Plan("omms", False, str(exc), [], [], clock.seconds, clock.counts)
    failures = []
    for attempt, (k, q_goals) in enumerate(candidates[:MAX_GRASPS_TRIED]):
        try:
            segments = plan_sequence(cell, task, arm, clock, k, q_goals, derive_seed(task.seed, 100 + attempt))
        except PlanningError as exc:
            failures.append(f"grasp {k}: {exc}")
            continue
        states, grasps = segments_to_states(cell, segments, task.initial_tool_pose)
        measure_acc(cell, states, grasps, clock)
        record_collisions(cell, states, grasps, task.initial_tool_pose, clock)
        return checked(cell, task, Plan("omms", True, None, states, grasps, clock.seconds, clock.counts))
    reason = (f"{len(candidates)} common grasps; the first {min(len(candidates), MAX_GRASPS_TRIED)} "
              f"could not be planned: " + "; ".join(failures))
    return Plan("omms", False, clock.explain(reason), [], [], clock.seconds, clock.counts)
