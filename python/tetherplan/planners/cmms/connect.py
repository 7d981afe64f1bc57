"""CMMS connect stage (SPEC §6.3): turn the kept slider candidates of a held
path into one continuous motion of the cable-holding arm, synchronised with
the tool-holding arm state by state.

Between two kept states the slider arm moves straight in joint space when
that is valid (laid onto the gap's states; when it needs more steps than
the gap has, the tool arm waits, its state repeated, so that no joint moves
more than the resolution between two states), or along a timed bridge (core
timed_bridge) planned against the tool arm's states one by one, waits
included, the cable's bend at T bounded by BRIDGE_BEND where that can be
planned. While the cell bounds the cable at the slider (WorkCell.
slider_bounds: its turn there and the slider's hole off it), every straight
motion, bridge and repair keeps within the bounds (or the motion's ends'
own, if more). A stretch no timed bridge crosses is crossed by both arms
together (repair.py), the tool arm leaving its OMMS path between two kept
states. Every synchronised state is re-validated with the tool, the slider
and the cable T -> S -> anchor, and A_cc over the whole sequence is checked
against the threshold. Failures raise PlanningError naming the states."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import _core
from ...cable import acc as acc_metric
from ...cable.at_slider import slider_folds, slider_tilts
from ...errors import PlanningError
from ..cell import SLIDER_OBJECT, TOOL_OBJECT, WorkCell
from ..seeds import derive_seed
from ..sequence import arms_at
from ..types import GraspUse, PlanState, StageClock
from .candidates import SliderCandidateSet
from .repair import REPAIR_WINDOWS, dual_bridge, goal_states, repair_window

BRIDGE_BEND = np.radians(35.0)  # rad at T that a timed bridge keeps to when it can
# Tree nodes a bridge may grow, within BRIDGE_BEND and then within the grasp
# bound: a budget of work, not of time, so that the same task and seed give
# the same plan on a quiet machine and on a loaded one (the task's
# time_limit only caps each bridge). A bridge within BRIDGE_BEND that is
# found is nearly always found at once (on the six paper benchmarks and ten
# random tasks, all but five of some 250 within 0.02 s, the slowest in
# 0.35 s); one that is not found spends its whole budget, so the looser
# bend is tried soon. A gap that cannot be bridged at all is better left to
# the next slider grasp, alpha_s or tool grasp.
BRIDGE_NODES = (2500, 25000)
# Within bounds at the slider (WorkCell.slider_bounds) a bridge gets the
# small budget whatever its bend: what it cannot find quickly the next,
# looser bounds usually can.
BOUNDED_BRIDGE_NODES = BRIDGE_NODES[0]


@dataclass
class SyncedPath:
    q: dict[str, np.ndarray]  # (M, dof) per arm name, both arms state by state
    source: np.ndarray       # (M,) index of the held state each synchronised state shows (waits repeat
                             # it; -1 on a repair's detour, where the tool arm is off its OMMS path)
    slider: np.ndarray       # (M, 3) slider centres S
    cables: np.ndarray       # (M, 3, 3) T, S, anchor
    acc: np.ndarray          # (M,) A_cc through the slider


@dataclass(frozen=True)
class SliderBounds:
    """rad the held cable may turn at the slider (fold, pi: unbounded) and
    the slider's hole may be held off the cable (tilt, pi/2: unbounded)
    along a slider motion (cable.at_slider)."""
    fold: float = float(np.pi)
    tilt: float = float(np.pi / 2)

    @property
    def args(self) -> tuple[float, float]:
        return float(self.fold), float(self.tilt)


UNBOUNDED = SliderBounds()


def _steps(a, b, resolution):
    return max(1, int(np.ceil(np.abs(np.asarray(b) - np.asarray(a)).max() / resolution - 1e-9)))


def _lay(cable_path: np.ndarray, tool_states: np.ndarray, indices: np.ndarray, resolution: float):
    """Lay a slider-arm path (start excluded) onto the gap's tool-arm states:
    resample it to the gap's length if it fits, else make the tool arm wait
    at the gap's start for the extra steps. Returns (tool-arm states,
    slider-arm states, held-state index per state)."""
    path = np.vstack(cable_path)
    lengths = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(path, axis=0)).max(axis=1))])
    need = _steps(path[0], path[-1], resolution) if len(path) == 2 else \
        int(np.ceil(lengths[-1] / resolution - 1e-9)) or 1
    gap = len(tool_states)
    count = max(gap, need)
    s = np.linspace(0.0, lengths[-1], count + 1)[1:]
    cable_q = np.array([np.interp(s, lengths, path[:, j]) for j in range(path.shape[1])]).T
    waits = count - gap
    tool_q = np.vstack([np.repeat(tool_states[:1], waits, axis=0), tool_states]) if waits else tool_states
    source = np.concatenate([np.repeat(indices[:1], waits), indices]) if waits else indices
    return tool_q, cable_q, source


class _Connector:
    def __init__(self, cell: WorkCell, held: list[PlanState], grasp: GraspUse, slider_arm: str,
                 slider_in_tcp: np.ndarray, task, clock: StageClock):
        self.cell, self.held, self.grasp, self.arm, self.task, self.clock = cell, held, grasp, slider_arm, task, clock
        self.slider_in_tcp = slider_in_tcp
        self.resolution = task.planner["resolution"]
        self.tool_arm = grasp.arm
        self.tool_q_all = np.array([s.q[grasp.arm] for s in held])
        self.tool_poses = np.array([s.tool_pose for s in held])

    def tool_poses_of(self, tool_q):
        """The tool's poses with the tool arm at `tool_q`: the held states'
        own, and those of a repair's detour (repair.py)."""
        return self.cell.robot.fk_batch(self.tool_arm, tool_q) @ self.grasp.tool_in_tcp

    def cables(self, tool_q, cable_q, sliders=None):
        """The cable T -> S -> anchor per state; `sliders`: the slider poses
        at cable_q, where the caller has them already."""
        tool = self.tool_poses_of(tool_q)
        tails = np.einsum("nij,j->ni", tool[:, :3, :3], self.cell.tool.tail) + tool[:, :3, 3]
        if sliders is None:
            sliders = self.slider_poses(cable_q)
        return self.cell.cables_through(tails, sliders[:, :3, 3])

    def slider_poses(self, cable_q):
        return self.cell.robot.fk_batch(self.arm, cable_q) @ self.slider_in_tcp

    def bounds_between(self, prev_index, prev_q, index, q_to) -> SliderBounds:
        """The bounds a slider motion from kept state prev_index (-1: before
        the path) to `index` keeps: the cell's while it sets them, each
        loosened to the motion's ends' own where those are beyond it (a
        motion need not do better than its ends, and cannot at them)."""
        if self.cell.slider_bounds is None:
            return UNBOUNDED
        fold, tilt = self.cell.slider_bounds
        folds, tilts = self.at_slider(self.tool_q_all[[max(prev_index, 0), index]], np.vstack([prev_q, q_to]))
        return SliderBounds(max(fold, float(folds.max()) + 1e-6), max(tilt, float(tilts.max()) + 1e-6))

    def at_slider(self, tool_q, cable_q):
        """(folds, tilts) of the held cable at the slider, rad per state."""
        sliders = self.slider_poses(cable_q)
        cables = self.cables(tool_q, cable_q, sliders)
        return slider_folds(cables), slider_tilts(sliders, cables)

    def within(self, bounds: SliderBounds, tool_q, cable_q) -> bool:
        if bounds == UNBOUNDED:
            return True
        folds, tilts = self.at_slider(tool_q, cable_q)
        return bool(folds.max() <= bounds.fold and tilts.max() <= bounds.tilt)

    def valid(self, tool_q, cable_q):
        scene = self.cell.scene
        cables = self.cables(tool_q, cable_q)
        ok, pairs = scene.check_states({self.tool_arm: tool_q, self.arm: cable_q}, cables)
        self.clock.count("collision_checks", len(tool_q))
        # A slider moved away from T takes cable from beyond it: past the
        # cable's length the modelled shape would be longer than the cable.
        short = ~self.cell.cables_reach(cables[:, 0], cables[:, 1])
        if short.any():
            ok = np.asarray(ok) & ~short
            pairs = [list(p) + ([("cable", "too short to reach the fixed end")] if s else [])
                     for p, s in zip(pairs, short)]
        return ok, pairs


class UnbridgedStretch(PlanningError):
    """No slider motion crosses held states first..last (inclusive)."""

    def __init__(self, first: int, last: int, reason: str):
        super().__init__(f"no valid slider motion over states {first}-{last}: {reason}")
        self.first, self.last = first, last

    def overlaps(self, other: "UnbridgedStretch") -> bool:
        return self.first <= other.last and other.first <= self.last


class BridgeError(PlanningError):
    """A timed bridge that was not found; `status` (a core PlanStatus) says
    which way it failed, the message says why for a person."""

    def __init__(self, status, reason: str):
        super().__init__(reason)
        self.status = status


def timed_bridge(cell: WorkCell, arm: str, q_from, q_to, tool_arm_states: np.ndarray, tool_poses: np.ndarray,
                 slider_in_tcp: np.ndarray, max_bend: float, resolution: float, time_limit: float, seed: int,
                 max_nodes: int = BRIDGE_NODES[-1], bounds: "SliderBounds | None" = None):
    """The cable arm `arm` from q_from (at tool-arm state 0) to q_to (at the
    last), planned against the tool arm's (G+1, dof) states one by one
    (core timed_bridge). Returns (state index per planned state, (M, dof)
    joints), start excluded, or raises BridgeError with the status and reason. The
    scene must hold the tool and slider attached as the states hold them."""
    robot = cell.robot
    # Full all-arms rows; the core replaces the moving arm's entries.
    by_name = arms_at(robot, arm, np.zeros((len(tool_arm_states), robot.dof(arm))), tool_arm_states)
    rows = np.hstack([by_name[a] for a in robot.arms])
    out = _core.timed_bridge(cell.scene.core, arm, np.asarray(q_from, float), np.asarray(q_to, float), rows,
                             np.asarray(tool_poses, float), cell.tool.tail, cell.tool.tail_normal, cell.anchor,
                             np.asarray(slider_in_tcp, float), cell.cable_shape, float(max_bend), float(resolution),
                             float(time_limit), int(seed), int(max_nodes), *(bounds or UNBOUNDED).args)
    if out.status != _core.PlanStatus.ok:
        raise BridgeError(out.status, out.reason)
    return out.index, out.q, int(out.validity_checks)


def _bridge_gap(c: _Connector, prev_index, prev_q, q_to, indices, seed, max_bend, max_nodes, bounds=None):
    """A gap the straight motion cannot cross: a timed bridge from the last
    kept state to the next, planned against the tool arm's states one by
    one, the tool arm waiting where the slider arm needs more steps; laid
    onto the states and re-validated."""
    start = max(prev_index, 0)
    gap = np.concatenate([[start], indices])
    c.clock.require(f"a slider motion over states {indices[0]}-{indices[-1]}")
    try:
        with c.clock.stage("rrt"):
            index, cable_q, checks = timed_bridge(c.cell, c.arm, prev_q, q_to, c.tool_q_all[gap], c.tool_poses[gap],
                                               c.slider_in_tcp, max_bend, c.resolution,
                                               c.clock.limit(c.task.planner["time_limit"]), seed, max_nodes,
                                               bounds)
        c.clock.count("collision_checks", checks)
    except PlanningError as exc:
        reason = str(exc)
        status = exc.status if isinstance(exc, BridgeError) else None
        ends = {_core.PlanStatus.invalid_start: (start, prev_q), _core.PlanStatus.invalid_goal: (indices[-1], q_to)}
        if status in ends:
            at, q = ends[status]
            _, pairs = c.valid(c.tool_q_all[[at]], q[None])
            reason += f" ({', '.join('-'.join(p) for p in pairs[0]) or 'the cable bends more than the threshold at T'})"
        raise UnbridgedStretch(int(indices[0]), int(indices[-1]), reason) from None
    finally:
        c.clock.count("rrt_queries")
    source = gap[index]
    tool_q = c.tool_q_all[source]
    ok, pairs = c.valid(tool_q, cable_q)
    if not ok.all():
        raise PlanningError(f"the timed bridge over states {indices[0]}-{indices[-1]} fails re-validation: "
                            f"{pairs[int(np.argmax(~ok))]}")
    return tool_q, cable_q, source


def _cross(c: _Connector, prev_index, prev_q, index, q_to, bends, seed):
    """The gap from kept state prev_index (-1: before the path) to kept
    state `index`: the straight motion laid onto its states when valid,
    else a timed bridge within each bend in turn; UnbridgedStretch when
    none is found."""
    indices = np.arange(prev_index + 1, index + 1)
    tool_q, cable_q, source = _lay([prev_q, q_to], c.tool_q_all[indices], indices, c.resolution)
    ok, _ = c.valid(tool_q, cable_q)
    # While the cell bounds the cable at the slider, the straight motion and
    # every bridge keep within the bounds, or the crossing fails (and the
    # CMMS is tried again within looser ones: planner.py).
    bounds = c.bounds_between(prev_index, prev_q, index, q_to)
    if ok.all() and c.within(bounds, tool_q, cable_q):
        return tool_q, cable_q, source
    budgets = BRIDGE_NODES[-len(bends):] if bounds == UNBOUNDED else [BOUNDED_BRIDGE_NODES] * len(bends)
    for k, (bend, budget) in enumerate(zip(bends, budgets)):
        try:
            return _bridge_gap(c, prev_index, prev_q, q_to, indices, seed, bend, budget, bounds)
        except PlanningError:
            if k == len(bends) - 1:
                raise


def _repaired(c: _Connector, parts, kept, position, prev_index, goals, candidates, q_start, bends, seed,
              unbridged: UnbridgedStretch):
    """The stretch `unbridged` crossed by both arms (repair.py) from a kept
    state before it to one after, in the first window and bend that plan:
    the crossings after the repair's start are dropped from `parts`, and
    (the position in `kept` of the state it ends at, its part) returned.
    Re-raises `unbridged`, the reason a repair was wanted, when none plans."""
    n = len(c.held)
    tried = []
    for back, ahead in REPAIR_WINDOWS:
        window = repair_window([p[0] for p in parts], kept[position:], prev_index, kept[position], goals, back,
                               ahead, n - 1)
        if window is None:
            break
        if window in tried:
            continue
        tried.append(window)
        s, e = window
        q_from = np.concatenate([c.tool_q_all[max(s, 0)], q_start if s < 0 else candidates.q[s]])
        q_to = np.concatenate([c.tool_q_all[e], candidates.q[e]])
        dof = len(c.tool_q_all[0])
        within = c.bounds_between(s, q_from[dof:], e, q_to[dof:])
        for k, bend in enumerate(bends):
            c.clock.require(f"a motion of both arms over states {s + 1}-{e}")
            try:
                with c.clock.stage("repair"):
                    q, checks = dual_bridge(c.cell, c.tool_arm, c.arm, q_from, q_to, c.grasp.tool_in_tcp,
                                            c.slider_in_tcp, bend, c.resolution,
                                            c.clock.limit(c.task.planner["time_limit"]), derive_seed(seed, k),
                                            bounds=within)
                c.clock.count("collision_checks", checks)
            except PlanningError:
                continue
            finally:
                c.clock.count("repair_queries")
            tool_q, cable_q = q[:, :dof], q[:, dof:]
            ok, pairs = c.valid(tool_q, cable_q)
            if not ok.all():
                raise PlanningError(f"the motion of both arms over states {s + 1}-{e} fails re-validation: "
                                    f"{pairs[int(np.argmax(~ok))]}")
            while parts and parts[-1][0] > s:
                parts.pop()
            source = np.full(len(q), -1)
            source[-1] = e
            c.clock.count("repairs")
            return int(np.flatnonzero(kept == e)[0]), (tool_q, cable_q, source)
    raise unbridged


def connect(cell: WorkCell, task, held: list[PlanState], grasp: GraspUse, candidates: SliderCandidateSet,
            slider_arm: str, slider_in_tcp: np.ndarray, q_start: np.ndarray, clock: StageClock,
            seed: int = 0, threshold: float = acc_metric.ACC_THRESHOLD) -> SyncedPath:
    """The slider arm from `q_start` (holding the slider before the first
    held state) through the kept candidates to the last held state."""
    kept = np.flatnonzero(candidates.kept)
    n = len(held)
    if len(kept) == 0:
        raise PlanningError(f"no slider placement is kept at any of the {n} states ({candidates.reasons()})")
    if kept[-1] != n - 1:
        raise PlanningError(f"the slider cannot be placed at the end of the path (states {kept[-1] + 1}-{n - 1}: "
                            f"{candidates.reasons()})")
    c = _Connector(cell, held, grasp, slider_arm, slider_in_tcp, task, clock)
    scene = cell.scene
    gripper = cell.robot.gripper(slider_arm)
    touch = list(gripper.finger_links + gripper.body_links)
    scene.attach(TOOL_OBJECT, grasp.arm, grasp.tool_in_tcp)
    scene.attach(SLIDER_OBJECT, slider_arm, slider_in_tcp, touch)
    scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT] + touch, robot_margin=cell.held_cable_robot_margin)
    # A bend at T up to the grasp angle beta adds nothing to A_cc (the
    # cable does not reach the hand yet), so a bridge may bend the cable up
    # to beta + threshold; A_cc over the whole sequence is checked below.
    # A cable bent that far at T is no longer "straight behind the tool"
    # (benchmark 1's bridges bent it 92 degrees while the tool waited), so
    # each bridge is first tried within BRIDGE_BEND.
    loosest = min(grasp.beta, np.pi / 2) + threshold
    bends = sorted({min(BRIDGE_BEND, loosest), loosest})
    goals = goal_states(held, task.goal_poses)
    parts: list[tuple] = []   # (last held index, tool-arm states, cable-arm states, source) per crossing
    try:
        prev_index, prev_q = -1, np.asarray(q_start, float)
        position = 0
        while position < len(kept):
            index = kept[position]
            try:
                part = _cross(c, prev_index, prev_q, index, candidates.q[index], bends, derive_seed(seed, position))
            except UnbridgedStretch as exc:
                position, part = _repaired(c, parts, kept, position, prev_index, goals, candidates, q_start, bends,
                                           derive_seed(seed, 1000 + position), exc)
                index = kept[position]
            parts.append((index, *part))
            prev_index, prev_q = index, candidates.q[index]
            position += 1
    finally:
        scene.set_cable(radius=cell.cable_radius)
        scene.detach(SLIDER_OBJECT)
        scene.detach(TOOL_OBJECT)
        scene.move_object(TOOL_OBJECT, task.initial_tool_pose)
    tool_q, cable_q = np.vstack([p[1] for p in parts]), np.vstack([p[2] for p in parts])
    source = np.concatenate([p[3] for p in parts])
    cables = c.cables(tool_q, cable_q)
    with clock.stage("acc"):
        acc = acc_metric.angle_accumulation(c.tool_poses_of(tool_q), cables[:, 1], cell.tool.tail,
                                            cell.tool.tail_normal, grasp.u, grasp.beta).acc
    if acc.max() > threshold:
        worst = int(np.argmax(acc))
        where = f"held state {source[worst]}" if source[worst] >= 0 else "a detour of the tool arm"
        raise PlanningError(f"A_cc reaches {np.degrees(acc.max()):.1f} deg (threshold {np.degrees(threshold):.0f}) "
                            f"at {where} along the connected slider motion")
    return SyncedPath({grasp.arm: tool_q, slider_arm: cable_q}, source, cables[:, 1], cables, acc)
