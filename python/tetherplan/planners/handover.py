"""The handover baseline "H" (SPEC §7): a dual-arm regrasp planner.

Nodes are (arm, grasp) holders able to hold the tool at a pose. The tool
visits the start pose and the goals in order; between two consecutive poses
it stays with its holder (a transfer) or is handed over once, at a handover
pose sampled in front of the robot where both hands hold it at the same
time, collision-free and IK-feasible. A dynamic programme over the poses
picks the sequence of least total joint-space motion (estimated by
straight-line joint distances); the chosen motions are then planned with
RRT-Connect, and a step whose motion cannot be planned is banned and the
search repeated, a bounded number of times. The cable goes straight T -> B;
A_cc is measured for whichever hand holds the tool, afresh after each
handover.
"""

from __future__ import annotations

import numpy as np

from ..errors import PlanningError
from .cell import WorkCell
from .invariants import checked
from .replan import first_feasible, planned_states, unplanned_reason
from .omms import PRE_GRASP_DISTANCE, back_off, plan_motion, plan_pick, plan_transfer
from .seeds import derive_seed
from .sequence import Holder, Segment, arms_at, other_arm, tool_held
from .types import Plan, StageClock

GRASPS_PER_ARM = 200           # an even subsample of each arm's grasp database, at the task's poses
HANDOVER_GRASPS_PER_ARM = 60   # a coarser one at handover poses, where pairs are checked


def handover_poses() -> list[np.ndarray]:
    """Tool poses on the robot's midline in front of the chest: lying across
    (axis along +y or -y), pointing forward, pointing down; two heights."""
    poses = []
    for x_axis, z_axis in (([0, 1, 0], [0, 0, 1]), ([0, -1, 0], [0, 0, 1]),
                           ([1, 0, 0], [0, 0, 1]), ([0, 0, -1], [1, 0, 0])):
        x, z = np.asarray(x_axis, float), np.asarray(z_axis, float)
        for height in (1.10, 1.22):
            pose = np.eye(4)
            pose[:3, :3] = np.column_stack([x, np.cross(z, x), z])
            pose[:3, 3] = [0.40, 0.0, height]
            poses.append(pose)
    return poses


class HandoverPlanner:
    def __init__(self, cell: WorkCell, task, clock: StageClock):
        self.cell, self.task, self.clock = cell, task, clock
        self.robot = cell.robot
        self.pre: dict[Holder, np.ndarray] = {}   # pre-grasp configurations at handover poses

    def subset(self, arm, count):
        """An even subsample of `count` grasps; smaller subsets are taken
        from the larger one, so that a grasp found at a handover pose is one
        that was also tried at the task's poses."""
        n = len(self.cell.grasps[arm])
        base = np.unique(np.linspace(0, n - 1, min(GRASPS_PER_ARM, n)).astype(int))
        if count >= len(base):
            return base
        return base[np.unique(np.linspace(0, len(base) - 1, count).astype(int))]

    def holders_at(self, pose, count=GRASPS_PER_ARM, approachable=False) -> dict[Holder, np.ndarray]:
        """(arm, grasp) -> IK solution, for holders valid at `pose` with the
        other arm at home. With `approachable` (handover poses), the
        pre-grasp pose behind the grasp must have an IK solution too: the
        taking hand comes in along it and the giving hand leaves along it."""
        robot, scene = self.robot, self.cell.scene
        out = {}
        distance = self.task.planner.get("approach_distance", PRE_GRASP_DISTANCE)
        for arm in robot.arms:
            ids = self.subset(arm, count)
            targets = pose @ self.cell.grasps[arm].tcp_in_object[ids]
            with self.clock.stage("ik"):
                q = robot.ik_batch(arm, targets, seeds=robot.home(arm))
                if approachable:
                    reachable = ~np.isnan(q).any(axis=1)
                    pre = np.full_like(q, np.nan)
                    if reachable.any():
                        pre[reachable] = robot.ik_batch(arm, np.array([back_off(t, distance) for t in targets[reachable]]),
                                                        seeds=q[reachable])
                    q[np.isnan(pre).any(axis=1)] = np.nan
                    for k, qp in zip(ids, pre):
                        self.pre[Holder(arm, int(k))] = qp
            self.clock.count("ik_calls", len(ids) * (2 if approachable else 1))
            home_other = robot.home(other_arm(robot, arm))
            with self.clock.stage("grasp_selection"):
                for k, qk in zip(ids, q):
                    if np.isnan(qk).any():
                        continue
                    holder = Holder(arm, int(k))
                    with tool_held(self.cell, holder, False, self.task.initial_tool_pose):
                        self.clock.count("collision_checks")
                        if scene.state_valid(arms_at(robot, arm, qk, home_other)):
                            out[holder] = qk
        return out

    def exchanges(self, pose, holders):
        """(giver, taker, q_giver, q_taker) that can hand over at `pose`: both
        hold the tool at once, the taker's pre-grasp is clear of the giver
        holding it, and the giver's pre-release is clear of the taker holding
        it. Batched: one path check per holder and pass."""
        robot, scene = self.robot, self.cell.scene
        ok_pairs = {}
        with self.clock.stage("handover_search"):
            for giver, q_g in holders.items():
                takers = [(h, q) for h, q in holders.items() if h.arm != giver.arm]
                if not takers:
                    continue
                q_t = np.array([q for _, q in takers])
                q_pre_t = np.array([self.pre[h] for h, _ in takers])
                fixed = np.repeat(q_g[None], len(takers), 0)
                with tool_held(self.cell, giver, True, self.task.initial_tool_pose):
                    both, _ = scene.check_states(arms_at(robot, giver.arm, fixed, q_t))
                with tool_held(self.cell, giver, False, self.task.initial_tool_pose):
                    coming, _ = scene.check_states(arms_at(robot, giver.arm, fixed, q_pre_t))
                self.clock.count("collision_checks", 2 * len(takers))
                for (t, _), a, b in zip(takers, both, coming):
                    ok_pairs[(giver, t)] = bool(a and b)
            for taker, q_t in holders.items():
                givers = [(h, q) for h, q in holders.items() if h.arm != taker.arm and ok_pairs.get((h, taker))]
                if not givers:
                    continue
                q_pre_g = np.array([self.pre[h] for h, _ in givers])
                with tool_held(self.cell, taker, False, self.task.initial_tool_pose):
                    leaving, _ = scene.check_states(arms_at(robot, taker.arm, np.repeat(q_t[None], len(givers), 0),
                                                            q_pre_g))
                self.clock.count("collision_checks", len(givers))
                for (g, _), good in zip(givers, leaving):
                    ok_pairs[(g, taker)] = bool(good)
        return [(g, t, holders[g], holders[t]) for (g, t), good in ok_pairs.items() if good]


def _dist(a, b):
    return float(np.abs(np.asarray(a) - np.asarray(b)).sum())


def _search(robot, layers, exchanges, banned):
    """Least-cost holder sequence through the layers. Returns the first
    holder and the steps (layer j, "stay" | "handover", previous holder,
    next holder, exchange index)."""
    by_giver: dict[Holder, list[int]] = {}
    for e_index, (_, giver, *_rest) in enumerate(exchanges):
        by_giver.setdefault(giver, []).append(e_index)
    best = {h: (_dist(robot.home(h.arm), q), None) for h, q in layers[0].items() if ("pick", h) not in banned}
    history = [best]
    for j in range(1, len(layers)):
        current = {}
        for h, (cost, _) in history[-1].items():
            q_prev = layers[j - 1][h]
            if h in layers[j] and ("stay", j, h) not in banned:
                c = cost + _dist(q_prev, layers[j][h])
                if c < current.get(h, (np.inf,))[0]:
                    current[h] = (c, ("stay", h, h, None))
            for e_index in by_giver.get(h, ()):
                _, giver, taker, q_g, q_t = exchanges[e_index]
                if taker not in layers[j] or ("handover", j, e_index) in banned:
                    continue
                c = (cost + _dist(q_prev, q_g) + _dist(robot.home(taker.arm), q_t) + _dist(q_g, robot.home(h.arm))
                     + _dist(q_t, layers[j][taker]))
                if c < current.get(taker, (np.inf,))[0]:
                    current[taker] = (c, ("handover", h, taker, e_index))
        if not current:
            return None
        history.append(current)
    end = min(history[-1], key=lambda h: (history[-1][h][0], h.arm, h.grasp))
    steps, h = [], end
    for j in range(len(layers) - 1, 0, -1):
        kind, prev, _, e_index = history[j][h][1]
        steps.append((j, kind, prev, h, e_index))
        h = prev
    return h, steps[::-1]


def _plan_steps(hp: HandoverPlanner, layers, exchanges, handover_pose_list, first, steps, seed):
    """Motion segments for a searched sequence; raises PlanningError with the
    step that failed as its `step` attribute."""
    cell, task, clock, robot = hp.cell, hp.task, hp.clock, hp.robot
    segments = []
    holder = first
    q_other = robot.home(other_arm(robot, holder.arm))
    try:
        segments += plan_pick(cell, task, holder.arm, holder.grasp, layers[0][holder], q_other,
                              derive_seed(seed, 0), clock)
    except PlanningError as exc:
        exc.step = ("pick", holder)
        raise
    for n, (j, kind, prev, nxt, e_index) in enumerate(steps):
        s = derive_seed(seed, 10 + 10 * n)
        q_from = layers[j - 1][prev]
        try:
            if kind == "stay":
                segments.append(plan_transfer(cell, task, prev, q_from, layers[j][nxt], q_other, s, clock))
                continue
            pose_index, giver, taker, q_g, q_t = exchanges[e_index]
            pose = handover_pose_list[pose_index]
            home_taker, home_giver = robot.home(taker.arm), robot.home(giver.arm)
            segments.append(plan_transfer(cell, task, giver, q_from, q_g, home_taker, s, clock))
            distance = task.planner.get("approach_distance", PRE_GRASP_DISTANCE)
            frame_t = pose @ cell.grasps[taker.arm].tcp_in_object[taker.grasp]
            q_pre_t = robot.ik(taker.arm, back_off(frame_t, distance), seed=q_t)
            frame_g = pose @ cell.grasps[giver.arm].tcp_in_object[giver.grasp]
            q_pre_g = robot.ik(giver.arm, back_off(frame_g, distance), seed=q_g)
            clock.count("ik_calls", 2)
            if q_pre_t is None or q_pre_g is None:
                raise PlanningError("no IK solution for a pre-grasp or pre-release pose at the handover")
            with tool_held(cell, giver, False, task.initial_tool_pose):
                in_t = plan_motion(cell, taker.arm, home_taker, q_pre_t, q_g, derive_seed(s, 1), task, clock)
            with tool_held(cell, giver, True, task.initial_tool_pose):
                close_t = plan_motion(cell, taker.arm, q_pre_t, q_t, q_g, derive_seed(s, 2), task, clock)
            with tool_held(cell, taker, True, task.initial_tool_pose):
                open_g = plan_motion(cell, giver.arm, q_g, q_pre_g, q_t, derive_seed(s, 3), task, clock)
            with tool_held(cell, taker, False, task.initial_tool_pose):
                out_g = plan_motion(cell, giver.arm, q_pre_g, home_giver, q_t, derive_seed(s, 4), task, clock)
            segments += [Segment("handover", taker.arm, in_t, q_g, giver),
                         Segment("handover", taker.arm, close_t, q_g, giver, both_hands=True),
                         Segment("handover", giver.arm, open_g, q_t, taker, both_hands=True),
                         Segment("handover", giver.arm, out_g, q_t, taker)]
            q_other = home_giver
            segments.append(plan_transfer(cell, task, taker, q_t, layers[j][nxt], q_other, derive_seed(s, 5), clock))
        except PlanningError as exc:
            exc.step = ("stay", j, nxt) if kind == "stay" else ("handover", j, e_index)
            raise
    return segments


def plan_handover(cell: WorkCell, task, clock: StageClock | None = None) -> Plan:
    clock = clock or StageClock()
    hp = HandoverPlanner(cell, task, clock)
    poses = [("start", task.initial_tool_pose)] + list(task.goals)
    layers = [hp.holders_at(p) for _, p in poses]
    for (name, _), layer in zip(poses, layers):
        if not layer:
            return Plan("handover", False, f"no hand and grasp can hold the tool at pose {name} "
                        "(IK or collisions rule out every grasp of both arms)", [], [], clock.seconds, clock.counts)
    handover_pose_list = handover_poses()
    exchanges = []
    for index, pose in enumerate(handover_pose_list):
        exchanges += [(index, *e) for e in hp.exchanges(pose, hp.holders_at(pose, HANDOVER_GRASPS_PER_ARM,
                                                                            approachable=True))]
    planned, failures = first_feasible(
        clock, lambda banned: _search(hp.robot, layers, exchanges, banned),
        lambda found, k: (found[1], _plan_steps(hp, layers, exchanges, handover_pose_list, *found,
                                                derive_seed(task.seed, 200 + k))))
    if planned is None:
        reason = unplanned_reason("no sequence of holders and handovers reaches every goal in order", failures)
        return Plan("handover", False, clock.explain(reason), [], [], clock.seconds, clock.counts)
    steps, segments = planned
    states, grasps = planned_states(cell, task, segments, clock)
    clock.count("handovers", sum(1 for _, kind, *_ in steps if kind == "handover"))
    return checked(cell, task, Plan("handover", True, None, states, grasps, clock.seconds, clock.counts))
