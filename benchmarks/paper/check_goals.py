#!/usr/bin/env python3
"""Common-grasp check of the paper's benchmark tasks (SPEC §5, §9).

The OMMS needs ONE grasp of the tool that works at the start pose and at
every goal of a task (with a balancer the tool cannot be put down to
regrasp). For each task in python/tetherplan/paper/tasks this script computes, per
pose, which grasps of the right arm's grasp database are feasible:

- IK: the TCP target ``tool_pose @ tcp_in_object[k]`` has a solution within
  the planning limits (``Robot.ik_batch``, seeded from home; the batch call
  uses the default budget of 100 restarts);
- collision-free: with the tool attached in the hand at that grasp and the
  other arm at home, nothing collides (self, other arm, table, obstacles,
  tool). When the home-seeded solution collides, one unseeded solve
  (another IK branch) is tried before the grasp is rejected;

and reports the grasps feasible at every pose of the task ("common"). As
extra information it also counts the common grasps whose pre-grasp at the
start (0.08 back along the approach axis, tool not yet held) is reachable
and free, and those for which the straight balancer cable T -> B misses the
robot at every pose (the OMMS ignores the cable; the CMMS steers it).

It also checks the goal catalogue's rules: positions at least 0.08 apart,
the tail point T below the balancer. Exit status 1 when a task has fewer
than --min-common common grasps or a rule is broken.

    .venv/bin/python benchmarks/paper/check_goals.py [--min-common 5] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import tetherplan as tp
from tetherplan.grasps.database import grasp_database
from tetherplan.paper import GOALS, TASKS
from tetherplan.io.task import load_goal_catalogue, load_task

MIN_SEPARATION = 0.08


def feasible_grasps(robot, scene, tool, tcp_in_object, pose, arm="right", obstacles=()):
    """(ik_ok, valid, q): per grasp, IK found / IK found and collision-free
    with the tool attached, and the configuration (NaN rows where none)."""
    other = [a for a in robot.arms if a != arm][0]
    q_other = robot.home(other)
    targets = pose @ tcp_in_object
    q = robot.ik_batch(arm, targets, seeds=robot.home(arm))
    ik_ok = ~np.isnan(q[:, 0])
    valid = np.zeros(len(q), dtype=bool)
    object_in_tcp = np.linalg.inv(tcp_in_object)
    scene.add_object("tool", tool.shapes, pose, offsets=tool.offsets)

    def is_valid(k, qk):
        scene.attach("tool", arm, object_in_tcp[k])
        both = {arm: qk, other: q_other}
        return scene.is_valid(both["right"], both["left"])

    retry = []
    for k in np.flatnonzero(ik_ok):
        valid[k] = is_valid(k, q[k])
        if not valid[k]:
            retry.append(k)
    if retry:
        q2 = robot.ik_batch(arm, targets[retry], rng_seed=1)
        for k, qk in zip(retry, q2):
            if not np.isnan(qk[0]) and is_valid(k, qk):
                valid[k] = True
                q[k] = qk
    scene.remove("tool")
    q[~valid] = np.nan
    return ik_ok, valid, q


def pregrasp_ok(robot, scene, tool, tcp_in_object, pose, candidates, distance, arm="right"):
    """Per candidate grasp index: the pre-grasp (``distance`` back along the
    approach axis) is reachable and free with the tool standing in the world."""
    other = [a for a in robot.arms if a != arm][0]
    back = np.eye(4)
    back[2, 3] = -distance
    targets = pose @ tcp_in_object[candidates] @ back
    q = robot.ik_batch(arm, targets, seeds=robot.home(arm)) if len(candidates) else np.zeros((0, 6))
    scene.add_object("tool", tool.shapes, pose, offsets=tool.offsets)
    ok = np.zeros(len(candidates), dtype=bool)
    for i, qk in enumerate(q):
        if not np.isnan(qk[0]):
            both = {arm: qk, other: robot.home(other)}
            ok[i] = scene.is_valid(both["right"], both["left"])
    scene.remove("tool")
    return ok


def cable_clear(robot, scene, tool, tcp_in_object, pose, anchor, qs, candidates, arm="right"):
    """Per candidate grasp: the straight cable T -> anchor misses everything
    with the tool in the hand in configuration qs[k]."""
    other = [a for a in robot.arms if a != arm][0]
    tail = pose[:3, :3] @ tool.tail + pose[:3, 3]
    cable = np.array([tail, anchor])
    object_in_tcp = np.linalg.inv(tcp_in_object)
    scene.add_object("tool", tool.shapes, pose, offsets=tool.offsets)
    ok = np.zeros(len(candidates), dtype=bool)
    for i, k in enumerate(candidates):
        scene.attach("tool", arm, object_in_tcp[k])
        both = {arm: qs[k], other: robot.home(other)}
        ok[i] = scene.is_valid(both["right"], both["left"], cable=cable)
    scene.remove("tool")
    return ok


def slider_at_rest(robot, scene, task, tool, tcp_in_object, q_hold, grasp, arm="right"):
    """(reachable, free, free while held): slider grasps of the other arm at
    the resting slider (centre slider_rest above T along T -> anchor, its z
    axis along the cable, x towards world +x), collision-free with the holding
    arm at home and the tool standing at its start pose, and with the tool held
    at grasp `grasp` in configuration q_hold."""
    other = [a for a in robot.arms if a != arm][0]
    slider = task.load_slider()
    sgrasps = grasp_database(slider, robot, other).tcp_in_object
    t = task.tail_point(task.initial_tool_pose)
    z = task.cable.anchor - t
    z /= np.linalg.norm(z)
    x = np.array([1.0, 0, 0]) - z[0] * z
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    pose[:3, 3] = task.slider_rest_position()
    q = robot.ik_batch(other, pose @ sgrasps, seeds=robot.home(other))
    reach = ~np.isnan(q[:, 0])
    scene.add_object("slider", slider.shapes, pose, offsets=slider.offsets)
    scene.add_object("tool", tool.shapes, task.initial_tool_pose, offsets=tool.offsets)
    s_in_tcp = np.linalg.inv(sgrasps)
    free, held = np.zeros(len(q), bool), np.zeros(len(q), bool)
    for k in np.flatnonzero(reach):
        scene.attach("slider", other, s_in_tcp[k])
        both = {arm: robot.home(arm), other: q[k]}
        free[k] = scene.is_valid(both["right"], both["left"])
    if grasp is not None:
        scene.attach("tool", arm, np.linalg.inv(tcp_in_object[grasp]))
        for k in np.flatnonzero(free):
            scene.attach("slider", other, s_in_tcp[k])
            both = {arm: q_hold, other: q[k]}
            held[k] = scene.is_valid(both["right"], both["left"])
    scene.remove("tool")
    scene.remove("slider")
    return int(reach.sum()), int(free.sum()), int(held.sum()), len(sgrasps)


def tip_direction(pose) -> str:
    d = pose[:3, 0]
    names = [("forward", 0, 1), ("back", 0, -1), ("left", 1, 1), ("right", 1, -1), ("up", 2, 1), ("down", 2, -1)]
    parts = [n for n, axis, sign in names if sign * d[axis] > 0.3]
    return "-".join(parts) + " (" + ", ".join(f"{v:+.2f}" for v in d) + ")"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tasks", type=Path, default=TASKS, help="folder of task YAML files")
    ap.add_argument("--goals", type=Path, default=GOALS, help="the goal catalogue")
    ap.add_argument("--min-common", type=int, default=5, help="fewest common grasps a task may have")
    ap.add_argument("--json", type=Path, help="also write the counts to this JSON file")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()

    tasks = [load_task(p) for p in sorted(args.tasks.glob("*.yaml"))]
    if not tasks:
        print(f"no task files in {args.tasks}", file=sys.stderr)
        return 1
    problems = []
    catalogue = load_goal_catalogue(args.goals)

    cache = {}  # (robot, tool, pose bytes, obstacles) -> feasibility
    report = {"tasks": {}, "goals": {}}
    setups = {}
    for task in tasks:
        key = (task.robot, task.tool, task.planner["holding_arm"], json.dumps(task.obstacles))
        if key not in setups:
            robot = tp.Robot.load(task.robot)
            tool = task.load_tool()
            grasps = grasp_database(tool, robot, task.planner["holding_arm"])
            scene = tp.Scene(robot)
            task.add_obstacles(scene)
            setups[key] = (robot, tool, grasps.tcp_in_object, scene)
        robot, tool, tcp, scene = setups[key]
        arm = task.planner["holding_arm"]
        poses = [("start", task.initial_tool_pose)] + list(task.goals)
        masks, qs = [], []
        for name, pose in poses:
            ck = key + (np.round(pose, 12).tobytes(),)
            if ck not in cache:
                cache[ck] = feasible_grasps(robot, scene, tool, tcp, pose, arm)
            ik_ok, valid, q = cache[ck]
            masks.append(valid)
            qs.append(q)
            report["goals"].setdefault(name, {"ik": int(ik_ok.sum()), "valid": int(valid.sum()),
                                              "position": pose[:3, 3].round(4).tolist(),
                                              "tip": pose[:3, 0].round(4).tolist()})
        common = np.flatnonzero(np.logical_and.reduce(masks))
        pre = pregrasp_ok(robot, scene, tool, tcp, task.initial_tool_pose, common,
                          task.planner["approach_distance"], arm)
        clear = np.ones(len(common), dtype=bool)
        if task.cable.mode == "balancer":
            for (_, pose), q in zip(poses, qs):
                clear &= cable_clear(robot, scene, tool, tcp, pose, task.cable.anchor, q, common, arm)
        side = np.abs(tcp[common, 0, 2]) < 0.3  # approach within ~17 degrees of across the body
        report["tasks"][task.name] = {
            "goals": task.goal_names, "common": int(len(common)), "common_side": int(side.sum()),
            "common_with_pregrasp": int(pre.sum()),
            "common_cable_clear": int(clear.sum()), "grasps": int(len(tcp)),
            "common_grasp_indices": common.tolist()}
        if len(common) < args.min_common:
            problems.append(f"{task.name}: only {len(common)} common grasps (< {args.min_common})")

    # Catalogue rules.
    positions = np.array([p[:3, 3] for _, p in catalogue])
    dmin, pair = np.inf, None
    for i in range(len(positions)):
        for j in range(i + 1, len(positions)):
            d = float(np.linalg.norm(positions[i] - positions[j]))
            if d < dmin:
                dmin, pair = d, (catalogue[i][0], catalogue[j][0])
    if dmin < MIN_SEPARATION:
        problems.append(f"goals {pair[0]} and {pair[1]} are only {dmin:.3f} apart (< {MIN_SEPARATION})")
    tool = tasks[0].load_tool()
    anchor = tasks[0].cable.anchor
    first = report["tasks"][tasks[0].name]["common_grasp_indices"]
    r_, t_, tcp_, s_ = next(iter(setups.values()))
    q_hold = None
    if first:
        _, _, q_all = feasible_grasps(r_, s_, t_, tcp_, tasks[0].initial_tool_pose, tasks[0].planner["holding_arm"])
        q_hold = q_all[first[0]]
    slider = slider_at_rest(r_, s_, tasks[0], t_, tcp_, q_hold, first[0] if first else None,
                            tasks[0].planner["holding_arm"])
    report["slider_at_rest"] = dict(zip(("ik", "free", "free_while_holding", "grasps"), slider))

    print(f"Grasp database: {len(next(iter(setups.values()))[2])} grasps for the "
          f"{tasks[0].planner['holding_arm']} arm; other arm at home.")
    print()
    print("Per pose (feasible = IK within limits and collision-free with the tool in the hand):")
    print(f"  {'pose':<6} {'position':<22} {'tip direction (tool +x)':<40} {'IK':>5} {'feasible':>8} {'T z':>6}")
    rows = [("start", tasks[0].initial_tool_pose)] + catalogue
    for name, pose in rows:
        g = report["goals"].get(name)
        if g is None:
            ck_setup = next(iter(setups.values()))
            r_, t_, tcp_, s_ = ck_setup
            ik_ok, valid, _ = feasible_grasps(r_, s_, t_, tcp_, pose, tasks[0].planner["holding_arm"])
            g = {"ik": int(ik_ok.sum()), "valid": int(valid.sum())}
            report["goals"][name] = g
        tz = float((pose[:3, :3] @ tool.tail + pose[:3, 3])[2])
        if name != "start" and tz >= anchor[2]:
            problems.append(f"goal {name}: tail point above the balancer")
        pos = "(" + ", ".join(f"{v:.3f}" for v in pose[:3, 3]) + ")"
        print(f"  {name:<6} {pos:<22} {tip_direction(pose):<40} {g['ik']:>5} {g['valid']:>8} {tz:>6.3f}")
    print(f"  closest goal positions: {pair[0]}-{pair[1]} {dmin:.3f} m apart (rule: >= {MIN_SEPARATION})")
    sp = tasks[0].slider_rest_position()
    print(f"  resting slider at ({sp[0]:.3f}, {sp[1]:.3f}, {sp[2]:.3f}), other arm: {slider[0]} of {slider[3]} slider "
          f"grasps reachable, {slider[1]} collision-free, {slider[2]} also with the tool held "
          f"(grasp {first[0] if first else '-'} of {tasks[0].name})")
    print()
    print("Per task (common = feasible at the start and at every goal):")
    print(f"  {'task':<8} {'goals':<14} {'common':>6} {'side grasps':>11} {'+pre-grasp':>10} "
          f"{'+cable T-B clear':>16}")
    for name, t in report["tasks"].items():
        print(f"  {name:<8} {','.join(t['goals']):<14} {t['common']:>6} {t['common_side']:>11} "
              f"{t['common_with_pregrasp']:>10} {t['common_cable_clear']:>16}")
    print("  side grasps: approach within 17 degrees of across the tool axis; +pre-grasp: the approach 0.08 back")
    print("  is reachable and free at the start; +cable T-B clear: the straight cable misses everything at every pose")
    print(f"\n({time.perf_counter() - t0:.1f} s)")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=1))
    for p in problems:
        print("PROBLEM:", p, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
