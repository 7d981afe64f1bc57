"""OMMS with table placements (planner "omms" where one grasp cannot do the
task): the tool-handling arm carries the tool through the goals and, where
its grasp cannot go on, puts the tool down on the table in a stable
placement and takes it up again in another grasp (a regrasp, without a
second hand: Wan et al.'s single-arm regrasp). The other arm stays at home.

The sequence is the cheapest one through the regrasp graph (graph.py);
its motions are planned with RRT-Connect, and a step that cannot be planned
is banned and the graph searched again, a bounded number of times. A_cc is
measured for each stretch of one grasp, afresh after every regrasp, as
after a handover. Only without a balancer: a balancer's pull would lift a
placed tool off the table."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...errors import PlanningError
from ...grasps.placements import table_placements
from ...world.scene import TABLE_TOP
from ..cell import PARKED, SLIDER_OBJECT, WorkCell
from ..invariants import checked
from ..replan import first_feasible, planned_states, unplanned_reason
from ..omms import plan_motion, plan_omms, plan_pick, plan_transfer
from ..seeds import derive_seed
from ..sequence import Holder, Segment, holding_arm, other_arm, tool_held
from ..types import Plan, StageClock
from .graph import RegraspGraph
from .holders import GRASPS_TRIED, PLACEMENT_GRASPS_TRIED, coarser, even_subset, holders_at

CABLE_CLEARANCE = 0.04   # m on the table between a placed tool and the cable lying there
LYING = 0.01             # m over the table top: cable this low lies on it


def _segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(P, S) distances in the plane from points to segments a -> b."""
    d = b - a
    t = np.clip(np.einsum("psk,sk->ps", points[:, None] - a[None], d) / np.maximum((d * d).sum(1), 1e-18), 0, 1)
    return np.linalg.norm(points[:, None] - (a[None] + t[..., None] * d[None]), axis=2)


def clear_of_lying_cable(cell: WorkCell, task, placement) -> bool:
    """Is the tool at `placement` clear of the cable where it lies on the
    table at the start (its modelled rest shape, hanging from T and lying
    on to F)? A tool put down on its own cable stands on it and topples.
    The part of the cable the tool drags along is off the table."""
    cable = cell.hanging_cable(cell.tail_world(task.initial_tool_pose), task.cable.length)
    low = cable[:, 2] < TABLE_TOP + LYING
    pairs = np.flatnonzero(low[:-1] & low[1:])
    if not len(pairs):
        return True
    body = cell.tool.mesh().convex_hull.vertices @ placement.pose[:3, :3].T + placement.pose[:3, 3]
    foot = body[body[:, 2] < TABLE_TOP + 0.05, :2]
    if not len(foot):
        return True
    return bool(_segment_distances(foot, cable[pairs, :2], cable[pairs + 1, :2]).min() >= CABLE_CLEARANCE)


class RegraspSearch:
    """The regrasp graph of a task, and the motions of a sequence through it."""

    def __init__(self, cell: WorkCell, task, clock: StageClock, arm: str, clear_of_tail: float = 0.0,
                 slider_rest: np.ndarray | None = None):
        """`clear_of_tail`: only grasps at least this far from the tail
        point along the tool (O+C: the cable and the slider hand need the
        room behind the tail); `slider_rest`: the slider's pose where it
        rests on the cable at the start (O+C), which the start's grasps
        must keep clear of."""
        self.cell, self.task, self.clock, self.arm = cell, task, clock, arm
        robot = cell.robot
        # The other arm, still while this one moves (home; the cable arm's
        # joints while it holds the slider, in O+C).
        self.q_other = robot.home(other_arm(robot, arm))
        frames = cell.grasps[arm].tcp_in_object
        from_tail = (frames[:, :3, 3] - cell.tool.tail) @ -cell.tool.tail_normal
        ids = even_subset(len(frames), GRASPS_TRIED)
        ids = ids[from_tail[ids] >= clear_of_tail]
        poses = [task.initial_tool_pose] + [pose for _, pose in task.goals]
        # The start pose is where the tool stands: its grasps must be approachable there.
        layers = []
        for j, pose in enumerate(poses):
            if slider_rest is not None:
                cell.scene.move_object(SLIDER_OBJECT, slider_rest if j == 0 else PARKED)
            layers.append(holders_at(cell, task, arm, pose, ids, clock, approachable=j == 0, resting=j == 0))
        self.placements = [p for p in table_placements(cell.tool) if clear_of_lying_cable(cell, task, p)]
        coarse = coarser(ids, PLACEMENT_GRASPS_TRIED)
        lift = task.planner["approach_distance"]
        held = [holders_at(cell, task, arm, p.pose, coarse, clock, approachable=True, resting=True, lift=lift)
                for p in self.placements]
        self.graph = RegraspGraph(robot.home(arm), layers, held)
        self.used: dict[int, int] = {}   # graph placement -> index in the plan's placements

    def _lifted(self, k, p):
        """The arm holding the tool in grasp k approach_distance above
        placement p, the height it is lowered from and lifted to (solved
        with the placement's grasps, holders_at)."""
        return self.graph.placements[p].up[k]

    def _transfer(self, k, q_from, q_to, seed, stage, phase="transfer"):
        seg = plan_transfer(self.cell, self.task, Holder(self.arm, k), q_from, q_to, self.q_other, seed,
                            self.clock, stage=stage)
        seg.phase = phase
        return seg

    def _take_up(self, k, p, seed):
        """Lift the tool from placement p in grasp k; returns (segment, q)."""
        q_placed = self.graph.placements[p].q[k]
        q_up = self._lifted(k, p)
        return self._transfer(k, q_placed, q_up, seed, f"lifting the tool off placement {p}"), q_up

    def _put_down(self, k, p, q_from, seed):
        q_placed = self.graph.placements[p].q[k]
        q_up = self._lifted(k, p)
        return [self._transfer(k, q_from, q_up, derive_seed(seed, 0), f"carrying the tool to placement {p}"),
                self._transfer(k, q_up, q_placed, derive_seed(seed, 1), f"lowering the tool onto placement {p}",
                               phase="place")]

    def regrasp_motions(self, p, k, k2, seed):
        """Let go of the resting tool, go round to grasp k2 and close."""
        holders, pose = self.graph.placements[p], self.placements[p].pose
        index = self.used.setdefault(p, len(self.used))
        arm, cell, task, clock = self.arm, self.cell, self.task, self.clock
        with tool_held(cell, None, False, pose):
            back = plan_motion(cell, arm, holders.q[k], holders.pre[k], self.q_other, derive_seed(seed, 0), task,
                               clock, stage=f"letting go of the tool at placement {p}")
            transit = plan_motion(cell, arm, holders.pre[k], holders.pre[k2], self.q_other, derive_seed(seed, 1),
                                  task, clock, stage=f"going round the tool at placement {p}")
            into = plan_motion(cell, arm, holders.pre[k2], holders.q[k2], self.q_other, derive_seed(seed, 2), task,
                               clock, stage=f"taking the tool at placement {p} in grasp {k2}")
        free = dict(free_pose=pose, placement=index)
        q2 = holders.q[k2]
        return [Segment("place", arm, back, self.q_other, None, **free),
                Segment("regrasp", arm, transit, self.q_other, None, **free),
                Segment("regrasp", arm, into, self.q_other, None, **free),
                Segment("regrasp", arm, np.vstack([q2, q2]), self.q_other, Holder(arm, k2))]

    def _step(self, previous, node, key, seed) -> list[Segment]:
        kind = key[0]
        k = node[3]
        q_prev = self.graph.q_of(previous)
        q_next = self.graph.q_of(node)
        if kind == "stay":
            name = self.task.goals[node[1] - 1][0]
            return [self._transfer(k, q_prev, q_next, seed, f"transfer to goal {name}")]
        if kind == "regrasp":
            return self.regrasp_motions(node[2], previous[3], k, seed)
        segments = []
        if previous[0] == "place":
            lift, q_prev = self._take_up(k, previous[2], derive_seed(seed, 5))
            segments.append(lift)
        if kind == "put":
            return segments + self._put_down(k, node[2], q_prev, seed)
        name = self.task.goals[node[1] - 1][0]
        return segments + [self._transfer(k, q_prev, q_next, seed, f"transfer to goal {name}")]

    def placements_used(self) -> list:
        """The table placements the last sequence planned puts the tool in, in order."""
        return [self.placements[p] for p, _ in sorted(self.used.items(), key=lambda item: item[1])]

    def motions(self, nodes, keys, seed) -> list[Segment]:
        """The segments of a searched sequence; a PlanningError carries the
        step that failed as its `step`."""
        self.used = {}
        self.segment_steps = []   # per segment, the step key that planned it
        segments = []
        for i, (node, key) in enumerate(zip(nodes, keys)):
            try:
                if key[0] == "pick":
                    planned = plan_pick(self.cell, self.task, self.arm, node[3], self.graph.q_of(node),
                                        self.q_other, derive_seed(seed, i), self.clock)
                else:
                    planned = self._step(nodes[i - 1], node, key, derive_seed(seed, i))
            except PlanningError as exc:
                exc.step = key
                raise
            segments += planned
            self.segment_steps += [key] * len(planned)
        return segments

    def step_of_state(self, segments, index: int):
        """The step key whose motion state `index` of segments_to_states(segments) is on."""
        end = 0
        for n, seg in enumerate(segments):
            end += len(seg.path) - (n > 0)
            if index < end:
                return self.segment_steps[n]
        return self.segment_steps[-1]


def plan_regrasp(cell: WorkCell, task, clock: StageClock | None = None) -> Plan:
    """The OMMS with regrasps through table placements, or a failure saying why."""
    clock = clock or StageClock()
    if cell.cable_mode != "fixed":
        return Plan("omms", False, "regrasps through table placements need a fixed cable end (cable.mode: "
                    "fixed): a balancer would pull the placed tool off the table", [], [], clock.seconds,
                    clock.counts)
    arm = holding_arm(cell.robot, task)
    with clock.stage("regrasp_graph"):
        search = RegraspSearch(cell, task, clock, arm)
    if not search.placements:
        return Plan("omms", False, f"the tool {cell.tool.name} has no stable placement on the table",
                    [], [], clock.seconds, clock.counts)
    planned, failures = first_feasible(
        clock, search.graph.search,
        lambda found, k: (found[1], search.motions(*found, derive_seed(task.seed, 500 + k))))
    if planned is None:
        reason = unplanned_reason("no sequence of grasps and table placements reaches every goal in order", failures)
        return Plan("omms", False, clock.explain(reason), [], [], clock.seconds, clock.counts)
    keys, segments = planned
    states, grasps = planned_states(cell, task, segments, clock)
    clock.count("regrasps", sum(1 for key in keys if key[0] == "regrasp"))
    return checked(cell, task, Plan("omms", True, None, states, grasps, clock.seconds, clock.counts,
                                    placements=search.placements_used()))


def with_regrasp_fallback(cell: WorkCell, task, clock: StageClock | None, single, regrasp) -> Plan:
    """`single` (one grasp throughout); with a fixed cable end, `regrasp`
    (through table placements) where that does not plan, or always with
    planner.regrasp: true, never with false."""
    clock = clock or StageClock()
    mode = task.planner.get("regrasp", "auto")
    if mode is True:
        return regrasp(cell, task, clock)
    plan = single(cell, task, clock)
    if plan.success or mode is False or cell.cable_mode != "fixed":
        return plan
    clock.count("single_grasp_failed")
    regrasped = regrasp(cell, task, clock)
    if regrasped.success:
        return regrasped
    return replace(regrasped, failure_reason=f"with one grasp: {plan.failure_reason}; with regrasps: "
                                             f"{regrasped.failure_reason}")


def plan_omms_or_regrasp(cell: WorkCell, task, clock: StageClock | None = None) -> Plan:
    """Planner "omms": one common grasp, or regrasps (with_regrasp_fallback)."""
    return with_regrasp_fallback(cell, task, clock, plan_omms, plan_regrasp)
