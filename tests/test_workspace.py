"""`tetherplan workspace --quick`: the outputs and their schema, and the
reachability answers checked against the URDF by an independent FK."""

import json

import numpy as np
import pytest

from tetherplan.cli.main import main
from tetherplan.verify.urdf_fk import UrdfReference
from tetherplan.analysis.workspace import HAND_ORIENTATIONS, IK_ATTEMPTS, Box, reachability, sphere_radius


@pytest.fixture(autouse=True)
def grasp_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("TETHERPLAN_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def test_quick_run_writes_the_json_and_the_heat_maps(tmp_path, capsys):
    assert main(["workspace", "--quick", "--out", str(tmp_path), "--quiet"]) == 0
    data = json.loads((tmp_path / "workspace.json").read_text())
    for key in ("best_xy", "best_count", "columns", "reference", "M_p", "G_p", "sphere_radius"):
        assert key in data
    xs, ys = data["grid"]["x"], data["grid"]["y"]
    assert len(data["columns"]) == len(xs) * len(ys)
    counts = [c[2] for c in data["columns"]]
    assert counts == sorted(counts, reverse=True) and data["best_count"] == counts[0] > 0
    assert data["best_xy"] == data["columns"][0][:2]
    assert data["reference"] == [0.40, 0.0, 1.45] and data["G_p"] > 0 and data["M_p"] > 0
    assert 0.0 <= data["sphere_radius"] <= 0.30
    assert np.asarray(data["slice"]["M"]).shape == (len(xs), len(ys))
    for name in ("columns.png", "manipulability_slice.png", "grasps_slice.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "best (x, y)" in capsys.readouterr().out


def test_reachable_cells_are_reached_by_the_urdf(nextage):
    """A cell marked reachable has an IK solution whose TCP, by a NumPy FK of
    the URDF (not the core's), is at the cell; the arms' cells mirror."""
    box = Box(lo=(0.2, -0.4, 1.0), hi=(0.6, 0.4, 1.5), step=0.1)
    reach = reachability(nextage, box)
    xs, ys, zs = box.axes()
    fk = UrdfReference(nextage.urdf_path)
    rng = np.random.default_rng(4)
    cells = np.argwhere(reach["right"])
    assert len(cells) > 10
    for i, j, k in cells[rng.choice(len(cells), 8, replace=False)]:
        target = np.array([xs[i], ys[j], zs[k]])
        found = False
        for rotation in HAND_ORIENTATIONS.values():
            pose = np.eye(4)
            pose[:3, :3], pose[:3, 3] = rotation, target
            q = nextage.ik("right", pose, seed=nextage.home("right"), rng_seed=1, max_attempts=IK_ATTEMPTS)
            if q is None:
                continue
            values = dict(zip(nextage.core.movable_joint_names(), nextage.full_configuration({"right": q})))
            tcp = fk.link_pose(nextage.tcp_link("right"), values)
            assert np.linalg.norm(tcp[:3, 3] - target) < 1e-4
            found = True
            break
        assert found
    # NEXTAGE is left-right symmetric: most cells one arm reaches, the other reaches mirrored.
    mirrored = reach["left"][:, ::-1, :]
    agreement = (mirrored == reach["right"]).mean()
    assert agreement > 0.9, agreement


def test_sphere_radius_by_hand():
    """Three shells about the reference: good, good, one bad point at 0.15."""
    reference = np.zeros(3)
    points = np.array([[0, 0, 0], [0.05, 0, 0], [0, 0.1, 0], [0, 0, -0.15], [0.2, 0, 0]], float)
    M = np.array([1.0, 0.9, 0.85, 0.5, 1.0])
    G = np.array([10, 9, 6, 10, 10])
    assert sphere_radius(points, M, G, reference, 1.0, 10, 0.05) == pytest.approx(0.10)
    G[2] = 4   # below half of G_p at 0.1
    assert sphere_radius(points, M, G, reference, 1.0, 10, 0.05) == pytest.approx(0.05)
