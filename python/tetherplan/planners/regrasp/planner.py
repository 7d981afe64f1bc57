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
from .holders import GRASPS_TRIED, PLACEMENT_GRASPS_TRIED, PoseHolders, coarser, even_subset, holders_at

CABLE_CLEARANCE = 0.04   # m on the table between a placed tool and the cable lying there
LYING = 0.01             # m over the table top: cable this low lies on it
# The tool is lowered onto a placement (and lifted off it) along a line
# this far from the vertical, coming from the side its fixed end F is on.
# Its slack cable hangs from the tail to the table and lies there; lowered
# straight down, the foot comes down where the cable has just been laid
# (the replays put the tool down on its own cable, and it moved or
# tipped). Coming in from F's side, it leaves the cable behind it.
DESCENT_TILT_DEG = 45.0
# States the hand holds the tool still on the placement before it opens:
# the arm settles on its target. Let go while the arm still trailed the
# slanted lowering, a replayed tool was left 2.4 mm short and tilted 1 deg.
SETTLE_STATES = 10


def segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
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
    return bool(segment_distances(foot, cable[pairs, :2], cable[pairs + 1, :2]).min() >= CABLE_CLEARANCE)


def lowered_from(cell: WorkCell, placement, distance: float) -> np.ndarray:
    """(3,) where the tool is lowered from onto `placement` (and lifted to
    off it), from the placed tool: `distance` along a line DESCENT_TILT_DEG
    from the vertical, over the side towards F."""
    towards = np.asarray(cell.anchor, float)[:2] - placement.pose[:2, 3]
    norm = np.linalg.norm(towards)
    tilt = np.radians(DESCENT_TILT_DEG) if norm > 1e-6 else 0.0
    side = towards / norm if norm > 1e-6 else np.zeros(2)
    return float(distance) * np.r_[np.sin(tilt) * side, np.cos(tilt)]


class RegraspSearch:
    """The regrasp graph of a task, and the motions of a sequence through it."""

    def __init__(self, cell: WorkCell, task, clock: StageClock, arm: str, clear_of_tail: float = 0.0,
                 slider_rest: np.ndarray | None = None, both_arms: bool = False):
        """`arm` holds the tool first; with `both_arms` a placement may also
        pass the tool to the other arm (put down by one hand, taken by the
        other, each going home meanwhile). `clear_of_tail`: only grasps at
        least this far from the tail point along the tool (O+C: the cable
        and the slider hand need the room behind the tail); `slider_rest`:
        the slider's pose where it rests on the cable at the start (O+C),
        which the start's grasps must keep clear of."""
        self.cell, self.task, self.clock, self.arm = cell, task, clock, arm
        robot = cell.robot
        # The other arm, still while this one moves (home; the cable arm's
        # joints while it holds the slider, in O+C).
        self.q_other = robot.home(other_arm(robot, arm))
        arms = [arm, other_arm(robot, arm)] if both_arms else [arm]
        poses = [task.initial_tool_pose] + [pose for _, pose in task.goals]
        self.placements = [p for p in table_placements(cell.tool) if clear_of_lying_cable(cell, task, p)]
        lift = task.planner["approach_distance"]
        layers = [PoseHolders({}, {}) for _ in poses]
        held = [PoseHolders({}, {}, {}) for _ in self.placements]
        for holder in arms:
            frames = cell.grasps[holder].tcp_in_object
            from_tail = (frames[:, :3, 3] - cell.tool.tail) @ -cell.tool.tail_normal
            ids = even_subset(len(frames), GRASPS_TRIED)
            ids = ids[from_tail[ids] >= clear_of_tail]
            # The start pose is where the tool stands: its grasps must be
            # approachable there. The arm asked to hold the tool picks it.
            for j, pose in enumerate(poses):
                if j == 0 and holder != arm:
                    continue
                if slider_rest is not None:
                    cell.scene.move_object(SLIDER_OBJECT, slider_rest if j == 0 else PARKED)
                layers[j] = layers[j].merge(holders_at(cell, task, holder, pose, ids, clock, approachable=j == 0,
                                                       resting=j == 0))
            coarse = coarser(ids, PLACEMENT_GRASPS_TRIED)
            held = [h.merge(holders_at(cell, task, holder, p.pose, coarse, clock, approachable=True, resting=True,
                                       lift=lowered_from(cell, p, lift))) for h, p in zip(held, self.placements)]
        self.graph = RegraspGraph({a: robot.home(a) for a in arms}, layers, held)
        self.used: dict[int, int] = {}   # graph placement -> index in the plan's placements

    def _lifted(self, k, p):
        """The arm holding the tool in grasp k approach_distance from
        placement p (lowered_from), where it is lowered from and lifted to (solved
        with the placement's grasps, holders_at)."""
        return self.graph.placements[p].up[k]

    def still(self, arm: str) -> np.ndarray:
        """The other arm's joints while `arm` moves: q_other while the
        search's own arm moves, and that arm at home while the other holds
        the tool."""
        return self.q_other if arm == self.arm else self.cell.robot.home(self.arm)

    def _transfer(self, k, q_from, q_to, seed, stage, phase="transfer"):
        seg = plan_transfer(self.cell, self.task, Holder(*k), q_from, q_to, self.still(k[0]), seed,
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
        lowering = self._transfer(k, q_up, q_placed, derive_seed(seed, 1), f"lowering the tool onto placement {p}",
                                  phase="place")
        lowering.path = np.vstack([lowering.path, np.repeat(np.asarray(q_placed)[None], SETTLE_STATES, 0)])
        return [self._transfer(k, q_from, q_up, derive_seed(seed, 0), f"carrying the tool to placement {p}"),
                lowering]

    def regrasp_motions(self, p, k, k2, seed):
        """Let go of the resting tool, go round to grasp k2 and close; where
        k2 is the other arm's, this hand goes home and that one comes from
        its home."""
        holders, pose = self.graph.placements[p], self.placements[p].pose
        index = self.used.setdefault(p, len(self.used))
        cell, task, clock = self.cell, self.task, self.clock
        arm, arm2 = k[0], k2[0]
        home = cell.robot.home
        with tool_held(cell, None, False, pose):
            back = plan_motion(cell, arm, holders.q[k], holders.pre[k], self.still(arm), derive_seed(seed, 0), task,
                               clock, stage=f"letting go of the tool at placement {p}")
            if arm2 == arm:
                rounds = [(arm, plan_motion(cell, arm, holders.pre[k], holders.pre[k2], self.still(arm),
                                            derive_seed(seed, 1), task, clock,
                                            stage=f"going round the tool at placement {p}"))]
            else:
                rounds = [(arm, plan_motion(cell, arm, holders.pre[k], home(arm), self.still(arm),
                                            derive_seed(seed, 1), task, clock,
                                            stage=f"the {arm} arm going home from placement {p}")),
                          (arm2, plan_motion(cell, arm2, home(arm2), holders.pre[k2], self.still(arm2),
                                             derive_seed(seed, 3), task, clock,
                                             stage=f"the {arm2} arm coming to placement {p}"))]
            into = plan_motion(cell, arm2, holders.pre[k2], holders.q[k2], self.still(arm2), derive_seed(seed, 2),
                               task, clock, stage=f"taking the tool at placement {p} in grasp {k2}")
        free = dict(free_pose=pose, placement=index)
        q2 = holders.q[k2]
        return ([Segment("place", arm, back, self.still(arm), None, **free)]
                + [Segment("regrasp", a, path, self.still(a), None, **free) for a, path in rounds]
                + [Segment("regrasp", arm2, into, self.still(arm2), None, **free),
                   Segment("regrasp", arm2, np.vstack([q2, q2]), self.still(arm2), Holder(*k2))])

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
                    arm, grasp = node[3]
                    planned = plan_pick(self.cell, self.task, arm, grasp, self.graph.q_of(node),
                                        self.still(arm), derive_seed(seed, i), self.clock)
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
    # One hand first; where that cannot do it (a goal only the other
    # reaches in a grasp it could take from the table), both.
    reasons = []
    for both_arms in (False, True):
        with clock.stage("regrasp_graph"):
            search = RegraspSearch(cell, task, clock, arm, both_arms=both_arms)
        if not search.placements:
            return Plan("omms", False, f"the tool {cell.tool.name} has no stable placement on the table",
                        [], [], clock.seconds, clock.counts)
        planned, failures = first_feasible(
            clock, search.graph.search,
            lambda found, k: (found[1], search.motions(*found, derive_seed(task.seed, 500 + k))))
        if planned is not None:
            break
        what = "nor passing the tool between the hands at a placement" if both_arms else \
            f"no sequence of grasps and table placements of the {arm} hand reaches every goal in order"
        reasons.append(unplanned_reason(what, failures))
        if clock.remaining() <= 0:
            break
    if planned is None:
        return Plan("omms", False, clock.explain("; ".join(reasons)), [], [], clock.seconds, clock.counts)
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
