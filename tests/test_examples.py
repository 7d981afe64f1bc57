"""The scripts in examples/ run on the public API and do what they say."""

import json
import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run_example(name, *args):
    argv = sys.argv
    sys.argv = [name, *map(str, args)]
    try:
        runpy.run_path(str(EXAMPLES / name), run_name="__main__")
    finally:
        sys.argv = argv


def test_examples_use_only_the_public_api():
    for script in EXAMPLES.glob("*.py"):
        text = script.read_text()
        assert "_core" not in text and "tetherplan._" not in text, script.name


def test_plan_and_plot(tmp_path, capsys):
    run_example("plan_and_plot.py", "--bench", 4, "--out", tmp_path)
    out = capsys.readouterr().out
    assert "omms+cmms" in out and "check ok" in out
    png = tmp_path / "bench4-acc.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for planner in ("omms+cmms", "omms"):
        result = json.loads((tmp_path / f"bench4-{planner}.json").read_text())
        assert result["summary"]["success"] and result["planner"] == planner


def test_own_tool_mesh(tmp_path, capsys):
    trimesh = pytest.importorskip("trimesh")
    run_example("own_tool_mesh.py", "--out", tmp_path)
    result = json.loads((tmp_path / "hexbar-omms.json").read_text())
    assert result["summary"]["success"] and result["tool"]["name"] == "hexbar"
    # The result's tool is the mesh: a hexagonal bar 0.24 long, 0.05 across the corners.
    vertices = np.asarray(result["tool"]["shapes"][0]["vertices"])
    np.testing.assert_allclose(np.ptp(vertices, axis=0), trimesh.load(tmp_path / "hexbar.stl").extents, atol=1e-6)
    np.testing.assert_allclose(np.ptp(vertices[:, 0]), 0.24, atol=1e-6)
    assert "check ok" in capsys.readouterr().out


def test_score_balancer_positions(tmp_path, capsys):
    run_example("score_balancer_positions.py", "--candidates", "0.45,0", "0.30,0.20", "--out", tmp_path)
    rows = json.loads((tmp_path / "balancer_scores.json").read_text())
    assert len(rows) == 2
    assert rows[0]["M_worst"] >= rows[1]["M_worst"]
    for r in rows:
        assert r["slider_rest"][2] == pytest.approx(1.45)
        assert 0 <= r["G_worst"] <= r["G_rest"] <= 64 and r["M_worst"] <= r["M_rest"] + 1e-12
    # Under the default balancer the slider hand reaches the rest point with some grasps.
    assert next(r for r in rows if r["balancer"][:2] == [0.45, 0.0])["G_rest"] > 0
    assert "best: B =" in capsys.readouterr().out


def test_score_balancer_positions_names_bad_candidates(capsys):
    with pytest.raises(SystemExit):
        run_example("score_balancer_positions.py", "--candidates", "0.45")
    assert "--candidates" in capsys.readouterr().err
