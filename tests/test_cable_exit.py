"""Grasps that would lie on the cable's straight exit from the tail are left
out of the work cell, the answer checked against python-fcl (an FCL built
apart from the core) on the screwdriver's grasps."""

import numpy as np
import pytest

import tetherplan as tp
from tetherplan.errors import TaskError
from tetherplan.grasps.cable_exit import clear_of_cable_exit, pinches_cable_exit
from tetherplan.grasps.database import GraspParameters, grasp_database, gripper_geometry
from tetherplan.paper import task_path
from tetherplan.planners.cell import build_cell
from tetherplan.world.objects import CABLE_EXIT, load_tool

fcl = pytest.importorskip("fcl")

CABLE_RADIUS = 0.004
TOLERANCE = 2e-4  # m: grasps this near contact are not compared


def _rotation_z_to(direction):
    z = np.asarray(direction, float) / np.linalg.norm(direction)
    helper = np.array([0.0, 1.0, 0.0]) if abs(z[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _fcl_gripper(shapes, offsets, tcp_in_tool):
    objects = []
    for shape, offset in zip(shapes, offsets):
        pose = tcp_in_tool @ offset
        if shape["kind"] == "convex":
            faces = np.asarray(shape["triangles"])
            flat = np.hstack([np.full((len(faces), 1), 3), faces]).ravel()
            geometry = fcl.Convex(np.asarray(shape["vertices"], float), len(faces), flat)
        elif shape["kind"] == "box":
            geometry = fcl.Box(*shape["dims"][:3])
        elif shape["kind"] == "cylinder":
            geometry = fcl.Cylinder(shape["dims"][0], shape["dims"][1])
        else:
            geometry = fcl.Sphere(shape["dims"][0])
        objects.append(fcl.CollisionObject(geometry, fcl.Transform(pose[:3, :3], pose[:3, 3])))
    return objects


def test_grasps_on_the_cable_exit_agree_with_python_fcl(nextage):
    tool = load_tool("screwdriver")
    grasps = grasp_database(tool, nextage, "right")
    ours = pinches_cable_exit(grasps, tool, nextage, "right", CABLE_RADIUS)
    assert 0 < ours.sum() < len(grasps)
    # The exit drawn again here: a capsule from T along υ, CABLE_EXIT long.
    centre = tool.tail + 0.5 * CABLE_EXIT * tool.tail_normal
    exit_capsule = fcl.CollisionObject(fcl.Capsule(CABLE_RADIUS, CABLE_EXIT),
                                       fcl.Transform(_rotation_z_to(tool.tail_normal), centre))
    rng = np.random.default_rng(3)
    sample = np.concatenate([rng.choice(np.flatnonzero(ours), 40, replace=False),
                             rng.choice(np.flatnonzero(~ours), 40, replace=False)])
    compared = 0
    for k in sample:
        opening = round(grasps.widths[k] / 2 + GraspParameters.clearance, 4)
        parts = _fcl_gripper(*gripper_geometry(nextage, "right", opening), grasps.tcp_in_object[k])
        gap = min(fcl.distance(p, exit_capsule, fcl.DistanceRequest(), fcl.DistanceResult()) for p in parts)
        contact = any(fcl.collide(p, exit_capsule, fcl.CollisionRequest(), fcl.CollisionResult()) > 0
                      for p in parts)
        if not contact and gap < TOLERANCE:
            continue
        assert bool(ours[k]) == contact, f"grasp {k}: ours {bool(ours[k])}, python-fcl {contact} (gap {gap:.5f} m)"
        compared += 1
    assert compared >= 70


def test_the_work_cell_keeps_only_grasps_that_leave_the_exit_free():
    task = tp.load_task(task_path(1))
    cell = build_cell(task)
    everything = grasp_database(cell.tool, cell.robot, "right")
    assert 0 < len(cell.grasps["right"]) < len(everything)
    assert not pinches_cable_exit(cell.grasps["right"], cell.tool, cell.robot, "right", task.cable.radius).any()
    # The ones kept are the database's, in its order.
    kept = clear_of_cable_exit(everything, cell.tool, cell.robot, "right", task.cable.radius)
    assert np.array_equal(kept.tcp_in_object, cell.grasps["right"].tcp_in_object)


def test_a_tool_yaml_sets_its_cable_exit(tmp_path, nextage):
    body = "tail: [-0.11, 0, 0]\ntail_normal: [-1, 0, 0]\nshapes:\n" \
           "  - {kind: cylinder, radius: 0.022, length: 0.22, axis: x, center: [0, 0, 0]}\n"
    free = tmp_path / "free.yaml"
    free.write_text(body + "cable_exit: 0\n")
    tool = load_tool(free)
    assert tool.cable_exit == 0
    grasps = grasp_database(tool, nextage, "right")
    assert not pinches_cable_exit(grasps, tool, nextage, "right", CABLE_RADIUS).any()
    for bad in ("-0.02", "'long'", "true"):
        path = tmp_path / "bad.yaml"
        path.write_text(body + f"cable_exit: {bad}\n")
        with pytest.raises(TaskError, match="cable_exit"):
            load_tool(path)
