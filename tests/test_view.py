"""`tetherplan view`: what the viewer shows of a result, the saved page
loaded in headless Chromium with no network (the scene's pixels checked:
the table, the blue tool, the grey robot, the playback bar), the live
server answering, and clear errors."""

import json
import threading
import time
import urllib.request

import numpy as np
import pytest

from tetherplan.cli.main import main
from tetherplan.paper import task_path
from tetherplan.view.frames import HIGH_ACC, LOW_ACC, view_data

import browser

pytest.importorskip("viser")

from tetherplan.view import viewer  # noqa: E402


@pytest.fixture(scope="module")
def result(planned):
    return planned(task_path(4), "omms")


def test_view_data_follows_the_result(result, nextage):
    data = view_data(result)
    assert data.states == len(result["states"])
    assert set(data.links) <= set(nextage.link_names) and "BASE" in data.links
    i = len(result["states"]) // 2
    np.testing.assert_allclose(data.tool_poses[i], result["states"][i]["tool_pose"])
    # The hand's TCP link at state i is where the robot's FK puts it.
    q = {"right": result["states"][i]["q_right"], "left": result["states"][i]["q_left"]}
    tcp = nextage.link_poses(q)["RARM_TCP"]
    np.testing.assert_allclose(nextage.fk("right", q["right"]), tcp, atol=1e-9)
    assert [name for name, _ in data.goals] == [g["name"] for g in result["task"]["goals"]]
    assert data.boxes[0]["name"] == "table"
    worst = int(np.argmax(data.acc_deg))
    assert data.acc_deg[worst] == pytest.approx(result["summary"]["max_acc_deg"])
    assert data.cable_colour(int(np.argmin(data.acc_deg))) == tuple(LOW_ACC)
    red = (data.acc_deg[worst] / data.threshold_deg)
    expected = tuple(int(round(c)) for c in (1 - red) * LOW_ACC + red * HIGH_ACC)
    assert data.cable_colour(worst) == expected


def test_page_states_cover_first_and_last():
    assert viewer.page_states(5) == [0, 1, 2, 3, 4]
    shown = viewer.page_states(1000, 400)
    assert shown[0] == 0 and shown[-1] == 999 and len(shown) == 400


def _share(png, test):
    """Fraction of pixels for which test(r, g, b) holds."""
    import io

    from PIL import Image

    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return float(np.mean(test(r, g, b))), image


@pytest.mark.skipif(browser.CHROMIUM is None, reason="Debian's chromium is not installed (make deps installs it)")
def test_saved_page_renders_the_scene_offline_in_headless_chromium(result, tmp_path):
    path = tmp_path / "b4.json"
    path.write_text(json.dumps(result))
    page = tmp_path / "b4.html"
    assert main(["view", str(path), "--html", str(page)]) == 0
    html = page.read_text()
    assert "<script src=" not in html and "<link rel=\"stylesheet\" href=\"http" not in html
    def seen(png):
        """(blank, table, tool, robot, progress) shares of the shot's pixels."""
        blank, image = _share(png, lambda r, g, b: (r > 245) & (g > 245) & (b > 245))
        table, _ = _share(png, lambda r, g, b: (r - b > 30) & (r > g) & (g > b))              # wooden table
        tool, _ = _share(png, lambda r, g, b: (b - r > 60) & (b - g > 25))                       # blue tool
        robot, _ = _share(png, lambda r, g, b: (abs(r - b) < 20) & (r > 120) & (r < 235))        # grey links
        # The playback bar along the bottom: viser's own time slider (blue progress).
        bottom = image[-60:]
        return blank, table, tool, robot, float(np.mean((bottom[..., 2] - bottom[..., 0]) > 100))

    def complete(shares):
        blank, table, tool, robot, progress = shares
        return blank < 0.97 and table > 0.01 and tool > 0.0005 and robot > 0.01 and progress > 0.01

    png = browser.screenshot(page.as_uri(), tmp_path / "viewer.png", offline=True,
                             shows=lambda png: complete(seen(png)))
    shares = seen(png)
    assert shares[0] < 0.97, "the page is blank"
    assert complete(shares), shares


def test_live_server_answers(result):
    port = viewer._free_port()
    data = view_data(result)
    thread = threading.Thread(target=viewer.serve, args=(data,),
                              kwargs={"port": port, "stop_after": 6.0, "say": lambda *_: None}, daemon=True)
    thread.start()
    deadline, html = time.monotonic() + 30, None
    while time.monotonic() < deadline and html is None:
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=5) as r:
                html = r.read().decode()
        except OSError:
            time.sleep(0.3)
    thread.join(30)
    assert html and "<html" in html.lower()


def test_a_result_without_states_is_a_clear_error(result, tmp_path, capsys):
    path = tmp_path / "empty.json"
    path.write_text(json.dumps(dict(result, states=[])))
    assert main(["view", str(path), "--html", str(tmp_path / "x.html")]) == 1
    assert "no states" in capsys.readouterr().err
