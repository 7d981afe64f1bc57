"""Seeded random tasks for judging the planners beyond the paper's six:
three goals each, the tool's orientation uniform over all rotations (its
tip direction uniform on the sphere), its centre in the region both arms
reach around the balancer, the tail above the table and well below the
balancer, and enough grasps that work at the start and at every goal for
the task to be a fair one (a task no single grasp can do is a handover
task, not a test of the cable planning)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import PlanningError
from ..geometry.transforms import pose_to_dict
from ..io.task import BALANCER_ANCHOR, Task, task_from_dict
from ..planners.cell import build_cell
from .replay_summary import model_contact_states, replay_summary
from ..planners.omms import common_grasps
from ..planners.registry import plan_task
from ..planners.types import StageClock
from ..verify.check import check_result
from ..world.scene import TABLE_TOP

# What a trial keeps of its replay's summary.
REPLAY_KEYS = ("replayed_whole", "fault", "max_deviation_held_m", "max_deviation_m", "cable_contact_states",
               "release_cable_contact_states", "cable_contact_share", "cable_contact_links")


@dataclass(frozen=True)
class RandomTaskSpace:
    # Tool centres: the dual-arm region around the balancer, where the
    # paper's goals lie (x 0.35-0.52, y -0.18-0.08, z 1.05-1.40), widened.
    x: tuple[float, float] = (0.32, 0.55)
    y: tuple[float, float] = (-0.18, 0.18)
    z: tuple[float, float] = (1.02, 1.42)
    goals: int = 3
    min_goal_spacing: float = 0.08     # m between any two goals (SPEC §9)
    tail_above_table: float = 0.05     # m: T over the table top
    tail_below_anchor: float = 0.34    # m: T under the balancer, so its cable goes up
    tip_above_table: float = 0.03      # m: the tool's tip over the table top
    min_common_grasps: int = 15        # grasps that work at the start and every goal
    holding_arm: str = "right"


def _pose_ok(pose: np.ndarray, task: Task, space: RandomTaskSpace, anchor_z: float) -> bool:
    r, p = pose[:3, :3], pose[:3, 3]
    tail = r @ task.tool_tail + p
    tip = p - r @ task.tool_tail          # the tail sits on the tool's axis, the tip opposite it
    return (TABLE_TOP + space.tail_above_table < tail[2] < anchor_z - space.tail_below_anchor
            and tip[2] > TABLE_TOP + space.tip_above_table)


def _draw_goals(rng, task: Task, space: RandomTaskSpace, anchor_z: float, tries: int = 1000):
    goals = []
    for _ in range(tries):
        pose = np.eye(4)
        pose[:3, :3] = Rotation.random(random_state=rng).as_matrix()
        pose[:3, 3] = [rng.uniform(*space.x), rng.uniform(*space.y), rng.uniform(*space.z)]
        if not _pose_ok(pose, task, space, anchor_z):
            continue
        if any(np.linalg.norm(pose[:3, 3] - g[:3, 3]) < space.min_goal_spacing for g in goals):
            continue
        goals.append(pose)
        if len(goals) == space.goals:
            return goals
    raise ValueError("random tasks: no goals satisfy the task space's constraints; widen it")


def random_tasks(count: int, seed: int = 0, space: RandomTaskSpace = RandomTaskSpace(),
                 base: dict | None = None, max_draws: int = 2000) -> list[tuple[Task, int]]:
    """`count` tasks (with the number of grasps common to their start and
    goals), drawn with `seed`; `base` is a task dict whose other keys
    (robot, tool, cable, planner, seed) the tasks share (the defaults if
    omitted). The same count, seed, space and base give the same tasks."""
    rng = np.random.default_rng(seed)
    base = dict(base or {"format": "tetherplan.task/1", "goals": []})
    template = task_from_dict({**base, "goals": base.get("goals") or [pose_to_dict(np.eye(4))]},
                              name="random_template")
    cell = build_cell(template)
    anchor_z = float(template.cable.anchor[2]) if template.cable.mode == "balancer" else BALANCER_ANCHOR[2]
    tasks = []
    for draw in range(max_draws):
        goals = _draw_goals(rng, template, space, anchor_z)
        poses = [("start", template.initial_tool_pose)] + [(f"r{k + 1}", g) for k, g in enumerate(goals)]
        try:
            common = len(common_grasps(cell, space.holding_arm, poses, StageClock()))
        except PlanningError:
            common = 0
        if common < space.min_common_grasps:
            continue
        name = f"random{seed}_{len(tasks) + 1:02d}"
        data = {**base, "name": name,
                "description": f"random task {len(tasks) + 1} of seed {seed} (draw {draw}); {common} common grasps",
                "goals": [{"name": f"r{k + 1}", **pose_to_dict(g)} for k, g in enumerate(goals)],
                "planner": {**base.get("planner", {}), "holding_arm": space.holding_arm}}
        tasks.append((task_from_dict(data, name=name), common))
        if len(tasks) == count:
            return tasks
    raise ValueError(f"random tasks: only {len(tasks)} of {count} tasks kept after {max_draws} draws")


def plan_and_check(task_data: dict, name: str, planner: str, replay: bool = False) -> dict:
    """One trial of a random-task sweep (a Ray task: plain data in and
    out): the task planned and, if planned, checked; the summary's numbers,
    the planning time, the checker's verdict and the states whose modelled
    cable touches the robot. With `replay`, a planned task is also replayed
    in PyBullet: whether it ran whole, the held cable's largest deviation
    and the share of states whose simulated cable touches the robot."""
    task = task_from_dict(task_data, name=name)
    started = time.perf_counter()
    result = plan_task(task, planner)
    seconds = time.perf_counter() - started
    s = result["summary"]
    report = check_result(result) if s["success"] else None
    row = {"success": s["success"], "failure_reason": s["failure_reason"], "max_acc_deg": s["max_acc_deg"],
           "mean_acc_deg": s["mean_acc_deg"], "max_acc_deg_before_release": s.get("max_acc_deg_before_release"),
           "states": s["states"], "seconds": round(seconds, 3),
           "stages": {k: round(v, 3) for k, v in s["planning_time"].items()},
           "check_ok": None if report is None else report.ok,
           "check_problems": None if report is None else report.problems[:5],
           "model_cable_contact_states": model_contact_states(result) if s["success"] else None}
    if replay and s["success"]:
        replayed = replay_summary(result)
        row["replay"] = {k: replayed[k] for k in REPLAY_KEYS}
    return row
