"""O+C's release: where every retreat of the open hand meets the slider
sliding onto the straightening cable, the hand carries the slider there
first and lets go where nothing slides."""

import numpy as np
import pytest

import tetherplan as tp
from conftest import SMALL_TASK
from tetherplan.planners.cell import SLIDER_OBJECT, TOOL_OBJECT, build_cell
from tetherplan.planners.cmms.release import _carry, released_slider_pose, straightening
from tetherplan.planners.types import StageClock


def test_carrying_the_slider_onto_the_straightened_cable(planned, tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text(SMALL_TASK)
    result = planned(path, "omms+cmms")
    assert result["summary"]["success"]
    task = tp.load_task(path)
    cell = build_cell(task)
    robot = cell.robot
    last = [s for s in result["states"] if s["phase"] == "transfer"][-1]
    q_tool, q_slider = np.array(last["q_right"]), np.array(last["q_left"])
    tool_pose, held_pose = np.array(last["tool_pose"]), np.array(last["slider_pose"])
    slider_in_tcp = np.linalg.inv(robot.fk("left", q_slider)) @ held_pose
    poses = straightening(cell, tool_pose, held_pose)
    assert len(poses) >= 2        # the cable has somewhere to straighten to
    grasp = np.linalg.inv(robot.fk("right", q_tool)) @ tool_pose
    cell.scene.add_object(SLIDER_OBJECT, cell.slider.shapes, held_pose, offsets=cell.slider.offsets)
    cell.scene.attach(TOOL_OBJECT, "right", grasp)
    try:
        carry = _carry(cell, task, "right", "left", q_tool, q_slider, tool_pose, poses, slider_in_tcp, StageClock())
    finally:
        cell.scene.detach(TOOL_OBJECT)
    steps = np.abs(np.diff(np.vstack([q_slider, carry]), axis=0)).max(axis=1)
    assert steps.max() <= task.planner["resolution"] + 1e-9
    end = robot.fk("left", carry[-1]) @ slider_in_tcp
    released = released_slider_pose(cell, tool_pose, held_pose)
    np.testing.assert_allclose(end[:3, 3], released[:3, 3], atol=1e-4)
    # Let go there, the slider is on the straight cable T -> B: nothing slides.
    tail = cell.tail_world(tool_pose)
    direction = (cell.anchor - tail) / np.linalg.norm(cell.anchor - tail)
    off_line = np.linalg.norm(np.cross(end[:3, 3] - tail, direction))
    assert off_line == pytest.approx(0.0, abs=1e-4)
