"""CMMS connect stage (SPEC §6.3): turn the kept slider candidates of a held
path into one continuous motion of the cable-holding arm, synchronised with
the tool-holding arm state by state.

Between two kept states the slider arm moves straight in joint space when
that is valid, or along an RRT-Connect bridge planned against the other
arm's states over the gap. Either motion is laid onto the gap's states; when
it needs more steps than the gap has, the tool arm waits (its state is
repeated) so that no joint moves more than the resolution between two
states. Every synchronised state is re-validated with the tool, the slider
and the cable T -> S -> anchor, and A_cc over the whole sequence is checked
against the threshold. Failures raise PlanningError naming the states."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import acc as acc_metric
from .cell import TOOL_OBJECT, WorkCell
from .cmms_candidates import SLIDER_OBJECT, SliderCandidateSet
from .errors import PlanningError
from .plan_types import GraspUse, PlanState, StageClock
from .rng_seeds import derive_seed


@dataclass
class SyncedPath:
    q_right: np.ndarray      # (M, dof) both arms, state by state
    q_left: np.ndarray
    source: np.ndarray       # (M,) index of the held state each synchronised state shows (waits repeat it)
    slider: np.ndarray       # (M, 3) slider centres S
    cables: np.ndarray       # (M, 3, 3) T, S, anchor
    acc: np.ndarray          # (M,) A_cc through the slider


def _steps(a, b, resolution):
    return max(1, int(np.ceil(np.abs(np.asarray(b) - np.asarray(a)).max() / resolution - 1e-9)))


def _lay(path_left: np.ndarray, rights: np.ndarray, indices: np.ndarray, resolution: float):
    """Lay a slider-arm path (start excluded) onto the gap's right-arm states:
    resample it to the gap's length if it fits, else make the tool arm wait
    at the gap's start for the extra steps."""
    path = np.vstack(path_left)
    lengths = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(path, axis=0)).max(axis=1))])
    need = _steps(path[0], path[-1], resolution) if len(path) == 2 else \
        int(np.ceil(lengths[-1] / resolution - 1e-9)) or 1
    gap = len(rights)
    count = max(gap, need)
    s = np.linspace(0.0, lengths[-1], count + 1)[1:]
    left = np.array([np.interp(s, lengths, path[:, j]) for j in range(path.shape[1])]).T
    waits = count - gap
    right = np.vstack([np.repeat(rights[:1], waits, axis=0), rights]) if waits else rights
    source = np.concatenate([np.repeat(indices[:1], waits), indices]) if waits else indices
    return right, left, source


class _Connector:
    def __init__(self, cell: WorkCell, held: list[PlanState], grasp: GraspUse, slider_arm: str,
                 slider_in_tcp: np.ndarray, task, clock: StageClock):
        self.cell, self.held, self.grasp, self.arm, self.task, self.clock = cell, held, grasp, slider_arm, task, clock
        self.slider_in_tcp = slider_in_tcp
        self.resolution = task.planner["resolution"]
        self.q_right_all = np.array([s.q_right for s in held])
        self.tool_poses = np.array([s.tool_pose for s in held])

    def cables(self, source, q_left):
        robot = self.cell.robot
        tool = self.tool_poses[source]
        tails = np.einsum("nij,j->ni", tool[:, :3, :3], self.cell.tool.tail) + tool[:, :3, 3]
        sliders = (robot.fk_batch(self.arm, q_left) @ self.slider_in_tcp)[:, :3, 3]
        anchors = np.repeat(self.cell.anchor[None], len(source), axis=0)
        return np.stack([tails, sliders, anchors], axis=1)

    def valid(self, right, left, source):
        scene = self.cell.scene
        ok, pairs = scene.check_path(right, left, self.cables(source, left))
        self.clock.count("collision_checks", len(right))
        return ok, pairs

    def bridge(self, q_from, q_to, rights, seed):
        with self.clock.stage("rrt"):
            path = self.cell.scene.plan_arm(self.arm, q_from, q_to, rights[0], seed=seed,
                                            time_limit=self.task.planner["time_limit"],
                                            resolution=self.resolution, other_path=rights)
        self.clock.count("rrt_queries")
        return path


def _bridge_gap(c: _Connector, prev_index, prev_q, q_to, indices, gap_rights, seed):
    """A gap the straight motion cannot cross. First a bridge planned
    against every tool-arm state of the gap (valid whatever the timing);
    if there is none, the tool arm waits at the gap's start while the
    slider arm moves on its own, then goes through the gap with the slider
    arm still. Either is laid onto the states and re-validated."""
    held_start = c.q_right_all[max(prev_index, 0)]
    tries = []
    try:
        path = c.bridge(prev_q, q_to, np.vstack([held_start[None], gap_rights]), seed)
        tries.append(_lay(list(path), gap_rights, indices, c.resolution))
    except PlanningError as exc:
        reason = str(exc)
    try:
        path = c.bridge(prev_q, q_to, held_start[None], derive_seed(seed, 1))
        waits = len(path) - 1
        right = np.vstack([np.repeat(held_start[None], waits, axis=0), gap_rights])
        left = np.vstack([path[1:], np.repeat(q_to[None], len(gap_rights), axis=0)])
        source = np.concatenate([np.repeat(max(prev_index, 0), waits), indices])
        tries.append((right, left, source))
    except PlanningError as exc:
        reason = str(exc)
    for right, left, source in tries:
        ok, pairs = c.valid(right, left, source)
        if ok.all():
            return right, left, source
        reason = f"{pairs[int(np.argmax(~ok))]}"
    raise PlanningError(f"no valid slider motion over states {indices[0]}-{indices[-1]}: {reason}")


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
    scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT] + touch)
    rights, lefts, sources = [], [], []
    try:
        prev_index, prev_q = -1, np.asarray(q_start, float)
        for n_gap, index in enumerate(kept):
            indices = np.arange(prev_index + 1, index + 1)
            gap_rights = c.q_right_all[indices]
            q_to = candidates.q[index]
            right, left, source = _lay([prev_q, q_to], gap_rights, indices, c.resolution)
            ok, _ = c.valid(right, left, source)
            if not ok.all():
                right, left, source = _bridge_gap(c, prev_index, prev_q, q_to, indices, gap_rights,
                                                  derive_seed(seed, n_gap))
            rights.append(right)
            lefts.append(left)
            sources.append(source)
            prev_index, prev_q = index, q_to
    finally:
        scene.set_cable(radius=cell.cable_radius)
        home = [cell.robot.home(a) for a in cell.robot.arms]
        scene.detach(SLIDER_OBJECT, *home)
        scene.detach(TOOL_OBJECT, *home)
        scene.move_object(TOOL_OBJECT, task.initial_tool_pose)
    q_right, q_left, source = np.vstack(rights), np.vstack(lefts), np.concatenate(sources)
    cables = c.cables(source, q_left)
    with clock.stage("acc"):
        acc = acc_metric.angle_accumulation(c.tool_poses[source], cables[:, 1], cell.tool.tail,
                                            cell.tool.tail_normal, grasp.u, grasp.beta).acc
    if acc.max() > threshold:
        worst = int(np.argmax(acc))
        raise PlanningError(f"A_cc reaches {np.degrees(acc.max()):.1f} deg (threshold {np.degrees(threshold):.0f}) "
                            f"at held state {source[worst]} along the connected slider motion")
    return SyncedPath(q_right, q_left, source, cables[:, 1], cables, acc)
