import json
import subprocess
import sys

from tetherplan.cli import main


def test_demo_writes_showcase(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "kinematics_showcase.json").read_text())
    assert set(report["arms"]) == {"right", "left"}
    for data in report["arms"].values():
        assert 0 < data["solved"] <= data["targets"]
        assert sum(r["targets"] for r in data["by_orientation"]) == data["targets"]
    assert "poses solved" in capsys.readouterr().out


def test_demo_unknown_robot_is_a_clean_error(tmp_path, capsys):
    assert main(["demo", "--robot", "nobody", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "unknown robot 'nobody'" in err and "Traceback" not in err


def test_entry_point_help():
    out = subprocess.run([sys.executable, "-m", "tetherplan.cli", "demo", "--help"],
                         capture_output=True, text=True, check=True).stdout
    assert "--out" in out
