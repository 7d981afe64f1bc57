import json
import subprocess
import sys

from tetherplan.cli.main import main


def test_demo_plans_checks_plots_and_animates(tmp_path, capsys):
    assert main(["demo", "--quick", "--out", str(tmp_path)]) == 0
    for planner in ("omms+cmms", "omms", "handover"):
        result = json.loads((tmp_path / f"bench4-{planner}.json").read_text())
        assert result["summary"]["success"]
    assert (tmp_path / "bench4-acc.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "bench4-omms+cmms.gif").read_bytes()[:3] == b"GIF"
    report = json.loads((tmp_path / "bench4-omms+cmms-sim.json").read_text())
    assert report["ok"] and report["totals"]["states_simulated"] == 150
    out = capsys.readouterr().out
    assert "max A_cc" in out and out.count(" ok ") == 3 and "results in" in out


def test_demo_unknown_robot_is_a_clean_error(tmp_path, capsys):
    assert main(["demo", "--robot", "nobody", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "unknown robot 'nobody'" in err and "Traceback" not in err


def test_entry_point_help():
    out = subprocess.run([sys.executable, "-m", "tetherplan.cli", "demo", "--help"],
                         capture_output=True, text=True, check=True).stdout
    assert "--out" in out
