"""Sweeps (analysis/sweep.py): trials in order with progress, serially and
as Ray tasks on a local Ray; workspace batches through the same path."""

import json

import numpy as np
import pytest

from tetherplan.analysis import workspace
from tetherplan.analysis.sweep import LOCAL, run_trials


def square_plus(x, offset=0):
    return x * x + offset


def test_serial_trials_keep_their_order_and_report_progress():
    ticks = []
    assert run_trials(square_plus, [(3,), (1, 10), (2,)], progress=ticks.append) == [9, 11, 4]
    assert ticks == [1, 1, 1]
    assert run_trials(square_plus, []) == []


def test_ray_trials_come_back_in_order(nextage):
    pytest.importorskip("ray")
    ticks = []
    arguments = [([k] * k,) for k in range(7, 0, -1)]      # a Python function Ray's workers can import
    assert run_trials(json.dumps, arguments, ray=LOCAL, progress=ticks.append) == [json.dumps(a) for a, in arguments]
    assert len(ticks) == 7


def test_workspace_batches_are_the_same_on_threads_and_by_description(nextage):
    """A Ray worker loads the robot from its description; its batch answers
    are the in-process ones."""
    points = np.array([[0.4, -0.2, 1.1], [0.35, -0.1, 1.2], [1.5, 0.0, 1.0]])
    by_robot = workspace.reach_job(nextage, "right", next(iter(workspace.HAND_ORIENTATIONS)), points)
    by_path = workspace.reach_job(str(nextage.description.path), "right", next(iter(workspace.HAND_ORIENTATIONS)),
                                  points)
    assert by_robot.tolist() == by_path.tolist() and not by_robot[2]


def test_a_random_task_reaches_a_ray_worker_unchanged():
    """benchmarks/random_tasks.py --ray sends each task as its dict: the
    worker's task is the drawn one."""
    from tetherplan.analysis.random_tasks import random_tasks
    from tetherplan.io.task import task_from_dict

    (task, _), = random_tasks(1, seed=0)
    assert task_from_dict(json.loads(json.dumps(task.to_dict())), name=task.name) == task
