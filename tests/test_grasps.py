"""Tools, the slider and their grasp databases."""

import numpy as np
import pytest

import tetherplan as tp
from tetherplan.grasps.database import GraspParameters, grasp_database, gripper_geometry
from tetherplan.world.scene import shape_distance
from tetherplan.world.objects import load_object, load_tool, tool_from_mesh


@pytest.fixture(scope="module")
def screwdriver():
    return load_tool("screwdriver")


def test_default_tool_and_slider(screwdriver):
    np.testing.assert_allclose(screwdriver.tail, [-0.11, 0, 0])
    np.testing.assert_allclose(screwdriver.tail_normal, [-1, 0, 0])
    bounds = screwdriver.mesh().bounds
    np.testing.assert_allclose(bounds[:, 0], [-0.11, 0.11], atol=1e-9)  # axis along tool x
    slider = load_object("slider")
    np.testing.assert_allclose(slider.mesh().extents, [0.04, 0.04, 0.05], atol=1e-9)


def test_cylinder_grasps_are_antipodal_and_free(nextage, screwdriver, tmp_path, monkeypatch):
    monkeypatch.setenv("TETHERPLAN_CACHE", str(tmp_path))
    grasps = grasp_database(screwdriver, nextage, "right")
    assert len(grasps) > 100
    frames = grasps.tcp_in_object
    # The jaws close across the cylinder: the jaw axis is radial, the TCP on
    # the axis, the width the diameter.
    np.testing.assert_allclose(np.abs(frames[:, 0, 1]), 0, atol=0.05)
    np.testing.assert_allclose(np.linalg.norm(frames[:, 1:3, 3], axis=1), 0, atol=2e-3)
    np.testing.assert_allclose(grasps.widths, 0.044, atol=1e-3)
    # Spread: positions along the body and many rotations about it.
    assert np.ptp(frames[:, 0, 3]) > 0.15
    angles = np.degrees(np.arctan2(frames[:, 2, 2], frames[:, 1, 2]))
    assert len(np.unique(np.round(angles / 30))) >= 10
    # Independent check of a few grasps: the opened gripper is clear of the body.
    shapes, offsets = gripper_geometry(nextage, "right", 0.044 / 2 + 0.004)
    for frame in frames[:: max(1, len(frames) // 20)]:
        for shape, offset in zip(shapes, offsets):
            d, hit = shape_distance(shape, frame @ offset, screwdriver.shapes[0], screwdriver.offsets[0])
            assert not hit


def test_cache_reused_and_keyed_by_geometry(nextage, screwdriver, tmp_path, monkeypatch):
    monkeypatch.setenv("TETHERPLAN_CACHE", str(tmp_path))
    params = GraspParameters(samples=150, approach_angles=6)
    first = grasp_database(screwdriver, nextage, "right", params)
    files = list((tmp_path / "grasps").glob("*.npz"))
    assert len(files) == 1
    again = grasp_database(screwdriver, nextage, "right", params)
    np.testing.assert_array_equal(first.tcp_in_object, again.tcp_in_object)
    thicker = load_tool("screwdriver")
    thicker.shapes[0]["dims"][0] = 0.03
    thicker._mesh = None
    other = grasp_database(thicker, nextage, "right", params)
    assert len(list((tmp_path / "grasps").glob("*.npz"))) == 2
    np.testing.assert_allclose(other.widths, 0.06, atol=1.5e-3)


def test_slider_grasps_fit_the_stroke(nextage, tmp_path, monkeypatch):
    monkeypatch.setenv("TETHERPLAN_CACHE", str(tmp_path))
    grasps = grasp_database(load_object("slider"), nextage, "left", GraspParameters(samples=200, approach_angles=8))
    assert len(grasps) > 20
    assert grasps.widths.max() + 2 * 0.004 <= nextage.gripper("left").stroke
    # The jaws close across the bore, on the 0.04 side faces, never on the
    # 0.05-apart faces the cable runs out of.
    jaw_axes = grasps.tcp_in_object[:, :3, 1]
    assert np.abs(jaw_axes[:, 2]).max() < 0.2
    np.testing.assert_allclose(grasps.widths, 0.04, atol=1.5e-3)


def test_an_object_without_a_bore_is_grasped_on_every_face_pair(nextage, tmp_path, monkeypatch):
    monkeypatch.setenv("TETHERPLAN_CACHE", str(tmp_path))
    solid = load_object("slider")
    solid.bore_axis = None
    grasps = grasp_database(solid, nextage, "left", GraspParameters(samples=200, approach_angles=8))
    assert np.abs(grasps.tcp_in_object[:, 2, 1]).max() > 0.9  # some jaws close along z


def test_tool_from_mesh(tmp_path, nextage, monkeypatch):
    trimesh = pytest.importorskip("trimesh")
    monkeypatch.setenv("TETHERPLAN_CACHE", str(tmp_path))
    path = tmp_path / "drill.stl"
    body = trimesh.creation.box(extents=[0.2, 0.05, 0.04])
    body.export(path)
    tool = tool_from_mesh(path, tail=[-0.1, 0, 0], tail_normal=[-2, 0, 0])
    np.testing.assert_allclose(tool.tail_normal, [-1, 0, 0])
    grasps = grasp_database(tool, nextage, "right", GraspParameters(samples=200, approach_angles=6))
    assert len(grasps) > 10
    assert set(np.round(grasps.widths, 3)) <= {0.04, 0.05}


def test_tool_file_errors(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nshapes:\n  - {kind: cylinder, radius: -1, length: 0.1}\ntail: [0, 0, 0]\ntail_normal: [1, 0, 0]\n")
    with pytest.raises(tp.TaskError, match=r"bad.yaml: shapes\[0\].radius: expected a positive number"):
        load_tool(bad)
    bad.write_text("name: x\nshapes:\n  - {kind: box, size: [0.1, 0.1, 0.1]}\n")
    with pytest.raises(tp.TaskError, match=r"bad.yaml: tail: missing required key"):
        load_tool(bad)
    with pytest.raises(tp.TaskError, match=r"unknown tool or object 'hammer'"):
        load_tool("hammer")


def test_a_bore_off_the_objects_z_axis_is_refused_by_name(tmp_path):
    from tetherplan.io.task import TaskError

    body = "name: ring\nshapes:\n  - {kind: box, size: [0.04, 0.04, 0.05], center: [0, 0, 0]}\n"
    path = tmp_path / "ring.yaml"
    path.write_text(body + "bore_axis: [1, 0, 0]\n")
    with pytest.raises(TaskError, match=r"ring.yaml: bore_axis: expected the object's z axis"):
        load_object(str(path))
    path.write_text(body + "bore_axis: null\n")
    assert load_object(str(path)).bore_axis is None
    path.write_text(body + "bore_axis: [0, 0, -2]\n")
    np.testing.assert_allclose(load_object(str(path)).bore_axis, [0, 0, -1])
