"""Where the cable arm of O+C with regrasps can hold the slider: at a node
of the regrasp graph (probed before a sequence's motions are planned), at
the end of the stretch a retaken grasp is to carry the slider along, clear
of the tool's foot where the tool is put down, and with which grasps it
takes the slider again where it was let go on the cable."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...grasps.database import grasp_database
from ..cell import SLIDER_OBJECT, TOOL_OBJECT
from ..cmms.candidates import slider_candidates, turned_grasp
from ..measure import grasp_use
from ..sequence import arms_at, other_arm, tool_held
from ..types import PlanState
from .planner import segment_distances

RANKED = 32   # slider grasps (an even subsample) ranked on the first stretch, and probed at a node
RETAKE_GRASPS = 64   # slider grasps (an even subsample) tried to take a let-go slider again
RETAKES = 4          # of those, nearest home first, planned


def slider_holdable_at(planner, node) -> bool:
    """Can the cable arm (the other of the node's tool arm, from home)
    hold the slider anywhere the CMMS may put it (relaxed, lifted and
    steep placements, A_cc within the threshold, clear) with any of an
    even subsample of its slider grasps (the one the first stretch's
    ranking draws from), the tool in the node's grasp and pose?"""
    cell, robot, search = planner.cell, planner.cell.robot, planner.search
    kind, j, p, k = node
    arm, slider_arm = k[0], other_arm(robot, k[0])
    if kind == "hold":
        pose = planner.task.initial_tool_pose if j == 0 else planner.task.goals[j - 1][1]
    else:
        pose = search.placements[p].pose
    q = {arm: np.asarray(search.graph.q_of(node), float), slider_arm: robot.home(slider_arm)}
    state = PlanState(q, np.asarray(pose, float), arm, 0, None, np.zeros((2, 3)), "transfer")
    use = grasp_use(cell, arm, k[1])
    database = grasp_database(cell.slider, robot, slider_arm)
    options = dict(planner.options, steep=True)
    try:
        for g in np.unique(np.linspace(0, len(database) - 1, min(RANKED, len(database))).astype(int)):
            found = slider_candidates(cell, [state], use, slider_arm, slider_grasp=int(g), max_skip=1, **options)
            planner.clock.count("ik_calls", found.ik_calls)
            if found.kept[0]:
                return True
        return False
    finally:
        cell.scene.move_object(SLIDER_OBJECT, planner.rest)


def first_unholdable(planner, nodes):
    """The first node after the start of a searched sequence where the
    cable arm cannot hold the slider (slider_holdable_at), or None:
    every stretch through it would fail there, after its motions."""
    for node in nodes[1:]:
        if node not in planner.holdable:
            with planner.clock.stage("slider_hold_probe"):
                planner.holdable[node] = slider_holdable_at(planner, node)
        if not planner.holdable[node]:
            return node
    return None


def holds_at_the_end(planner, ahead, grasps) -> dict:
    """slider grasp -> can the cable arm hold the slider in it at the
    last state of `ahead` (the held states and tool grasp of the stretch
    that follows)?"""
    states, use = ahead
    out = {}
    for g in sorted(grasps):
        found = slider_candidates(planner.cell, states[-1:], use, planner.slider_arm, slider_grasp=int(g), max_skip=1,
                                  **planner.options)
        planner.clock.count("ik_calls", found.ik_calls)
        out[g] = bool(found.kept[0])
    planner.cell.scene.move_object(SLIDER_OBJECT, planner.rest)
    return out


# Where the tool is put down, the cable beyond the slider hangs straight
# down from S to the table (a slack cable has no stiffness to carry it
# out along the bore) and lies where it lands, and the last centimetres of
# the lowering feed it on there. Held over the tool (on its axis), S drops
# it onto the foot: the replays put the tool down on its own cable and it
# moved 8-14 mm or tipped. So S is held this far (horizontally) from the
# foot while the tool is lowered onto the table.
FOOT_CLEARANCE = 0.06          # m from S's plumb line to the nearest point of the foot
# m from the foot to the straight line from S's plumb line to F, along
# which the cable lying on the table is drawn as the cable is pulled.
LYING_LINE_CLEARANCE = 0.03
CLEAR_TILTS_DEG = (40.0, 50.0, 60.0)   # T -> S turned from the cable's exit υ
CLEAR_SCALES = (1.25, 1.0)              # |T -> S| in alpha_s
CLEAR_AZIMUTHS = 12                     # directions about the vertical
FOOT_HEIGHT = 0.005            # m above its lowest point: the tool's points that stand on the table
# m: the lowering is a straight line in joint space, a few millimetres off
# the line in the workspace.
LOWERING_SWAY = 0.01
# Of the lowering's states, the share an offset must hold the slider at
# (the last among them); the connect stage bridges the others, as it
# bridges any candidates' gaps.
HELD_THROUGH_THE_LOWERING = 0.75


def lowering_start(held, approach: float) -> int:
    """The first of `held`'s last states that lower the tool onto its
    placement (its last state), from approach_distance away."""
    end = held[-1].tool_pose[:3, 3]
    i = len(held) - 1
    while i > 0:
        if np.linalg.norm(held[i - 1].tool_pose[:3, 3] - end) > approach + LOWERING_SWAY:
            break
        i -= 1
    return i


def offsets_clear_of_the_foot(cell, pose, alpha_s: float, towards) -> np.ndarray:
    """(V, 3) T -> S in the tool frame, S's plumb line FOOT_CLEARANCE or
    more from the foot of the tool standing at `pose` and the line from it
    to F LYING_LINE_CLEARANCE or more; those whose S is on the side of
    `towards` (a point in the world: the cable arm's, whose hand then stays
    on its own side of the tool, out of the tool hand's way round it)
    first, each way least turned from υ first."""
    body = cell.tool.mesh().convex_hull.vertices @ pose[:3, :3].T + pose[:3, 3]
    foot = body[body[:, 2] < body[:, 2].min() + FOOT_HEIGHT, :2]
    centre = foot.mean(axis=0)
    tail = pose[:3, :3] @ cell.tool.tail + pose[:3, 3]
    up = pose[:3, :3] @ (cell.tool.tail_normal / np.linalg.norm(cell.tool.tail_normal))
    e1 = np.cross(up, [0.0, 0.0, 1.0] if abs(up[2]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(up, e1)
    anchor = np.asarray(cell.anchor, float)[:2]
    wanted = np.asarray(towards, float)[:2] - centre
    wanted /= max(np.linalg.norm(wanted), 1e-9)
    found = []
    for tilt in np.radians(CLEAR_TILTS_DEG):
        for scale in CLEAR_SCALES:
            for az in 2 * np.pi * np.arange(CLEAR_AZIMUTHS) / CLEAR_AZIMUTHS:
                direction = np.cos(tilt) * up + np.sin(tilt) * (np.cos(az) * e1 + np.sin(az) * e2)
                s = tail + scale * alpha_s * direction
                if (np.linalg.norm(foot - s[:2], axis=1).min() < FOOT_CLEARANCE
                        or segment_distances(foot, s[None, :2], anchor[None]).min() < LYING_LINE_CLEARANCE):
                    continue
                out = s[:2] - centre
                away = np.degrees(np.arccos(np.clip(out @ wanted / np.linalg.norm(out), -1.0, 1.0)))
                found.append((round(away / (360 / CLEAR_AZIMUTHS)), tilt, -scale, pose[:3, :3].T @ (s - tail)))
    found.sort(key=lambda f: f[:3])
    return np.array([f[3] for f in found]).reshape(-1, 3)


def clear_of_the_foot_at_the_put_down(planner, candidates, held, use, g, slider_in_tcp, q_before):
    """The candidates with the slider held clear of the foot
    (offsets_clear_of_the_foot, one offset for the whole lowering) while
    the tool is lowered onto its placement: the first offset at which the
    cable arm can hold it in the last state and in most others (one core
    call per offset tried, each over the whole lowering); the candidates
    as they are where none can."""
    first = lowering_start(held, planner.task.planner["approach_distance"])
    kept = np.flatnonzero(candidates.kept[:first])
    seed = candidates.q[kept[-1]] if len(kept) else q_before
    options = dict(planner.options, relaxed=False, lifts=())
    robot = planner.cell.robot
    own_side = robot.fk(planner.slider_arm, robot.home(planner.slider_arm))[:3, 3]
    for offset in offsets_clear_of_the_foot(planner.cell, held[-1].tool_pose, planner.options["alpha_s"], own_side):
        found = slider_candidates(planner.cell, held[first:], use, planner.slider_arm, slider_grasp=g, seed=seed,
                                  slider_in_tcp=slider_in_tcp, offsets=offset[None], **options)
        planner.clock.count("ik_calls", found.ik_calls)
        if not found.kept[-1] or found.kept.mean() < HELD_THROUGH_THE_LOWERING:
            continue
        planner.clock.count("put_downs_held_clear_of_the_foot")
        fields = {}
        for name in ("positions", "slider_poses", "grasp", "q", "verdict", "acc", "placement", "cables"):
            values = np.array(getattr(candidates, name), copy=True)
            values[first:] = getattr(found, name)
            fields[name] = values
        return replace(candidates, **fields)
    return candidates


def retake_grasps(planner, resting, q_tool, pose, ahead=None):
    """(slider grasp, joints) with which `planner`'s cable arm takes the
    slider where it rests, turned about the cable as the hand likes, clear
    of the tool arm at q_tool and of the placed tool; nearest home first,
    RETAKES of them. With `ahead` (the next stretch's held states and tool
    grasp), those that hold the slider where that stretch ends come first."""
    cell, robot, scene = planner.cell, planner.cell.robot, planner.cell.scene
    database = grasp_database(cell.slider, robot, planner.slider_arm)
    ids = np.unique(np.linspace(0, len(database) - 1, min(RETAKE_GRASPS, len(database))).astype(int))
    variants = [(int(g), t) for g in ids for t in turned_grasp(database.tcp_in_object[g])]
    q = robot.ik_batch(planner.slider_arm, np.array([resting @ t for _, t in variants]),
                       seeds=robot.home(planner.slider_arm))
    planner.clock.count("ik_calls", len(variants))
    found = np.flatnonzero(~np.isnan(q).any(axis=1))
    if not len(found):
        return []
    scene.move_object(SLIDER_OBJECT, resting)
    with tool_held(cell, None, False, pose):
        ok, _ = scene.check_states(arms_at(robot, planner.slider_arm, q[found],
                                           np.repeat(np.asarray(q_tool)[None], len(found), 0)))
    planner.clock.count("collision_checks", len(found))
    scene.move_object(TOOL_OBJECT, planner.task.initial_tool_pose)
    good = found[np.asarray(ok, bool)]
    home = robot.home(planner.slider_arm)
    good = good[np.argsort(np.abs(q[good] - home).sum(axis=1), kind="stable")]
    if ahead is not None:
        # A grasp the hand cannot hold the slider in where the next
        # stretch ends would fail there, after that stretch's motions.
        holds = holds_at_the_end(planner, ahead, {variants[i][0] for i in good})
        good = good[np.argsort([not holds[variants[i][0]] for i in good], kind="stable")]
    return [(variants[i][0], q[i]) for i in good[:RETAKES]]
