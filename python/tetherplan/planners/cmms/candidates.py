"""CMMS candidates and discarding (SPEC §6.1-6.2): for every state of a
tool-holding path, the slider position of the paper's Eq. 5 and whether the
cable-holding arm can hold the slider there. One core call does the whole
path (IK over the slider's orientations about the cable for one slider
grasp, each orientation followed along the path from its own previous
solution, then per state the orientation that makes the arm's whole motion
shortest; left-arm and cable collisions); A_cc with the cable through the slider is
then computed over the whole path in one more call, and states over the
threshold are discarded too. Where Eq. 5 itself cannot be held, relaxed
placements (slider_placements) are tried in the same call; with a balancer,
while the cell bounds the cable's turn at the slider (WorkCell.slider_bounds),
a placement that turns it further is tried turned towards B just enough to
keep within the bound, and a state no placement holds within it is
discarded (the connection bridges it). The connection
of kept states into a motion is cmms_connect.py."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import islice

import numpy as np

from ... import _core
from ...cable import acc as acc_metric
from ...grasps.database import grasp_database
from ...world.scene import TABLE_TOP
from ..cell import SLIDER_OBJECT, TOOL_OBJECT, WorkCell
from ..types import GraspUse, PlanState, StageClock
from .laid_cable import arm_links

TURNS = 16           # slider orientations about the cable tried per state
Verdict = _core.Verdict
VERDICTS = {
    Verdict.kept: "kept",
    Verdict.no_ik: "no IK solution for any slider grasp within the joint limits",
    Verdict.arm_collides: "the cable-holding arm or the slider collides",
    Verdict.cable_collides: "a cable segment collides with the robot or the environment",
    Verdict.acc_over_threshold: "A_cc over the threshold",
    Verdict.cable_too_short: "the cable is too short to pass through the slider to its fixed end",
    Verdict.folds_at_slider: "the cable folds at the slider beyond the bound, even turned towards B",
    Verdict.hangs_on_arm: "the slack cable beyond the slider hangs onto the tool arm",
}
KEPT = int(Verdict.kept)  # verdict arrays hold int(Verdict.x), so numpy masks compare with these
# Relaxed placements (slider_placements): tilts of the cable away from υ,
# and scales of alpha_s, tried when Eq. 5 itself cannot be held. A tilt
# bends the cable at T by that angle, up to 28 deg: below the A_cc
# threshold whichever way it bends.
TILTS_DEG = (12.0, 20.0, 28.0)
# Steep tilts, only where those leave the cable arm no hold (a tail pointing
# at the robot's chest, or down close to the table): they pass A_cc (judged
# on every candidate) bent away from the hand, where up to 90 deg adds
# nothing, or towards it by no more than beta plus the threshold. Tried
# everywhere, they cost a median random task's candidates up to four times
# as much, and bend the cable hard at the tail where a gentler placement
# would have done a few states later.
STEEP_TILTS_DEG = (45.0, 65.0, 85.0)
AZIMUTHS = 8
SCALES = (0.75, 1.3, 1.8)
# m the slack beyond the slider (a fixed end), hanging from it to the
# table, is kept from the tool arm at each held state. Drawn straight to F,
# the modelled cable passed over a tool held tail-up below the slider; the
# replayed one hung onto the tool hand and was caught between the gripper
# and the tool or the wrist, and thrown.
HANG_CLEARANCE = 0.01
MAX_SKIP = 16  # states; an orientation's runs of states it cannot hold are mostly wrist limits, tens of states long


@dataclass
class SliderCandidateSet:
    positions: np.ndarray      # (N, 3) slider centres S
    slider_poses: np.ndarray   # (N, 4, 4), z along the cable towards the anchor, before `turn`
    grasp: np.ndarray          # (N,) index into `tcp_in_slider` (the turn used), -1 when discarded
    tcp_in_slider: np.ndarray  # (turns, 4, 4) the one slider grasp, the slider turned about the cable
    q: np.ndarray              # (N, dof) the cable arm's solution, NaN rows when discarded
    verdict: np.ndarray        # (N,) int(Verdict.x), a key of VERDICTS
    acc: np.ndarray            # (N,) A_cc with the cable through S
    ik_calls: int
    collision_checks: int
    placement: np.ndarray      # (N,) index into the placements tried (0 is Eq. 5), -1 when discarded
    cables: np.ndarray         # (N, K, 3) the modelled cable T -> S -> anchor

    @property
    def kept(self) -> np.ndarray:
        return self.verdict == KEPT

    def reasons(self) -> dict[str, int]:
        values, counts = np.unique(self.verdict, return_counts=True)
        return {VERDICTS[Verdict(int(v))]: int(c) for v, c in zip(values, counts)}


def hanging_clear_of(cell: WorkCell, tool_arm: str) -> dict:
    """slider_candidates' options that keep the slack hanging beyond S off
    `tool_arm` (its chain, hand and fingers): with a fixed end, where it
    hangs; none with a balancer, which pulls it straight up."""
    if cell.cable_mode != "fixed":
        return {}
    return dict(hang_clear_of=arm_links(cell.robot, tool_arm), hang_clearance=HANG_CLEARANCE)


def turned_grasp(tcp_in_slider: np.ndarray, turns: int = TURNS) -> np.ndarray:
    """One slider grasp with the slider turned about its hole (z) axis: the
    cable is round, so while the hand holds the slider it may turn it about
    the cable freely; these are the orientations tried at each state."""
    out = []
    for k in range(turns):
        a = 2 * np.pi * k / turns
        turn = np.eye(4)
        turn[:2, :2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
        out.append(turn @ tcp_in_slider)
    return np.array(out)


def slider_placements(tail_normal: np.ndarray, alpha_s: float, relaxed: bool = False,
                      lifts=(), steep: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(V, 3) T -> S offsets in the tool frame and (V,) world-z lifts: Eq. 5
    (alpha_s υ) first; with `relaxed`, also alpha_s scaled and the cable
    tilted away from υ (TILTS_DEG, and with `steep` STEEP_TILTS_DEG, in
    AZIMUTHS directions); each `lift` raises every one of those (to carry
    the cable over an obstacle)."""
    v = np.asarray(tail_normal, float) / np.linalg.norm(tail_normal)
    offsets = [alpha_s * v]
    if relaxed:
        offsets += [scale * alpha_s * v for scale in SCALES]
        e1 = np.cross(v, [1.0, 0.0, 0.0] if abs(v[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(v, e1)
        for tilt in np.radians(TILTS_DEG + (STEEP_TILTS_DEG if steep else ())):
            for az in 2 * np.pi * np.arange(AZIMUTHS) / AZIMUTHS:
                side = np.cos(az) * e1 + np.sin(az) * e2
                offsets.append(alpha_s * (np.cos(tilt) * v + np.sin(tilt) * side))
    all_lifts = [0.0] + [float(h) for h in lifts]
    placements = np.array([o for _ in all_lifts for o in offsets])
    return placements, np.repeat(all_lifts, len(offsets))


def slider_candidates(cell: WorkCell, states: list[PlanState], grasp: GraspUse, slider_arm: str,
                      slider_grasp: int = 0, alpha_s: float = 0.12, threshold: float = acc_metric.ACC_THRESHOLD,
                      clearance: float = 0.05, relaxed: bool = False, lifts=(),
                      seed: np.ndarray | None = None, turns=None, max_skip: int = MAX_SKIP,
                      steep: bool = False, slider_in_tcp: np.ndarray | None = None,
                      offsets: np.ndarray | None = None, hang_clear_of=(),
                      hang_clearance: float = 0.0) -> SliderCandidateSet:
    """Candidates for `states` (all held by `grasp`), the slider held by
    `slider_arm` with grasp `slider_grasp` of its database throughout (the
    hand does not regrasp; it may turn the slider about the cable), the
    other arm following the states' own joints. Only Eq. 5 unless `relaxed`
    or `lifts` add placements (slider_placements, `steep` its steep tilts)
    tried where it fails.
    `seed`: the cable arm's joints before the path (home by default), where
    its motion starts. `turns`: which of the TURNS orientations about the
    cable the hand may use (all by default). `slider_in_tcp`: the slider in
    the hand as the hand really holds it (the grasp turned as it was taken
    at rest), with which the slider's collisions are judged, as the connect
    stage judges them; the grasp's own by default. `offsets`: (V, 3) T -> S
    in the tool frame to try instead of slider_placements' (no lifts).
    `hang_clear_of`: with a fixed end, robot links the slack beyond S,
    hanging as a catenary from S to where it touches down, must keep
    `hang_clearance` from (verdict hangs_on_arm where it does not)."""
    robot, scene = cell.robot, cell.scene
    if any(s.holding_arm != grasp.arm for s in states):
        raise ValueError("states: every state must hold the tool with the given grasp")
    database = grasp_database(cell.slider, robot, slider_arm)
    if not 0 <= slider_grasp < len(database):
        raise ValueError(f"slider_grasp: expected an index below {len(database)}, got {slider_grasp}")
    tcp_in_slider = turned_grasp(database.tcp_in_object[slider_grasp])
    if turns is not None:
        tcp_in_slider = tcp_in_slider[np.asarray(turns, int)]
    if slider_in_tcp is None:
        slider_in_tcp = np.linalg.inv(database.tcp_in_object[slider_grasp])
    gripper = robot.gripper(slider_arm)
    touch = list(gripper.finger_links + gripper.body_links)
    if SLIDER_OBJECT not in scene.objects:
        scene.add_object(SLIDER_OBJECT, cell.slider.shapes, np.eye(4), offsets=cell.slider.offsets)
    if not alpha_s > 0:
        raise ValueError(f"alpha_s: expected a positive distance along the tail normal, got {alpha_s}")
    if not (np.isfinite(hang_clearance) and hang_clearance >= 0.0):
        raise ValueError(f"hang_clearance: expected a distance of 0 m or more, got {hang_clearance}")
    if offsets is None:
        placements, lift_z = slider_placements(cell.tool.tail_normal, alpha_s, relaxed, lifts, steep)
    else:
        placements = np.asarray(offsets, float).reshape(-1, 3)
        lift_z = np.zeros(len(placements))
    tool_poses = np.array([s.tool_pose for s in states])
    all_arms = np.array([np.concatenate([s.q[a] for a in robot.arms]) for s in states])
    scene.attach(TOOL_OBJECT, grasp.arm, grasp.tool_in_tcp)
    # The cable runs through the slider and between the fingers holding it.
    scene.set_cable(radius=cell.cable_radius, ignore=[SLIDER_OBJECT] + touch, robot_margin=cell.held_cable_robot_margin)
    try:
        out = _core.slider_candidates(
            scene.core, slider_arm, SLIDER_OBJECT, touch, tool_poses, all_arms, cell.tool.tail,
            cell.tool.tail_normal, cell.anchor, placements, lift_z, TABLE_TOP + float(clearance), tcp_in_slider,
            slider_in_tcp, robot.home(slider_arm) if seed is None else np.asarray(seed, float), cell.cable_shape,
            max_skip=int(max_skip), max_fold=cell.held_fold_bound, hang_clear_of=list(hang_clear_of),
            hang_radius=cell.cable_radius + float(hang_clearance) if hang_clear_of else 0.0)
    finally:
        scene.set_cable(radius=cell.cable_radius)
        scene.detach(SLIDER_OBJECT)
        scene.detach(TOOL_OBJECT)
        scene.move_object(TOOL_OBJECT, states[0].tool_pose)
    positions = out.positions
    acc = acc_metric.angle_accumulation(tool_poses, positions, cell.tool.tail, cell.tool.tail_normal,
                                        grasp.u, grasp.beta).acc
    verdict = out.verdict.copy()
    verdict[(verdict == KEPT) & (acc > threshold)] = int(Verdict.acc_over_threshold)
    kept = verdict == KEPT
    grasp_index = np.where(kept, out.grasp, -1)
    q = out.q.copy()
    q[~kept] = np.nan
    return SliderCandidateSet(positions, out.slider_poses, grasp_index, tcp_in_slider, q, verdict, acc,
                              int(out.ik_calls), int(out.collision_checks), np.where(kept, out.placement, -1),
                              out.cables)


def ranked_slider_grasps(cell: WorkCell, states: list[PlanState], grasp: GraspUse, slider_arm: str,
                         samples: int = 5, grasps: int = 64, clock: StageClock | None = None, **options):
    """(kept count, slider grasp) over an even subsample of the slider's
    grasps, judged at `samples` evenly spaced states, best first (ties by
    index), as a generator: a cheap first cut before running the candidates
    over the whole path. A grasp that cannot hold the slider at the last
    state counts 0 (the motion must end with the slider held: connect.py),
    however many others it keeps. The subsample is judged in index order,
    and a grasp keeping every probe state is given at once (no later grasp
    can rank above it), so a caller whose first grasp works judges no more;
    the others follow, best first, once all are judged."""
    database = grasp_database(cell.slider, cell.robot, slider_arm)
    tried = np.unique(np.linspace(0, len(database) - 1, min(grasps, len(database))).astype(int))
    probe = [states[i] for i in np.unique(np.linspace(0, len(states) - 1, samples).astype(int))]
    partial = []
    for g in tried:
        if clock is not None:
            clock.require("ranking the slider grasps")
        # The last state first: most grasps that fail it are found out there alone.
        if not slider_candidates(cell, probe[-1:], grasp, slider_arm, slider_grasp=int(g), max_skip=1,
                                 **options).kept[0]:
            partial.append((0, int(g)))
            continue
        c = slider_candidates(cell, probe, grasp, slider_arm, slider_grasp=int(g), max_skip=1, **options)
        kept = int(c.kept.sum()) if c.kept[-1] else 0
        if kept == len(probe):
            yield kept, int(g)
        else:
            partial.append((kept, int(g)))
    yield from sorted(partial, key=lambda item: (-item[0], item[1]))


def rank_slider_grasps(cell: WorkCell, states: list[PlanState], grasp: GraspUse, slider_arm: str,
                       samples: int = 5, grasps: int = 64, clock: StageClock | None = None, wanted: int | None = None,
                       **options) -> list[tuple[int, int]]:
    """ranked_slider_grasps as a list: the first `wanted` entries, or all."""
    return list(islice(ranked_slider_grasps(cell, states, grasp, slider_arm, samples, grasps, clock, **options),
                       wanted))
