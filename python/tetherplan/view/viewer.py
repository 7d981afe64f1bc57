"""`tetherplan view`: a result in 3-D in the browser, served by viser
(extra `[view]`), or saved as one self-contained HTML page.

The scene: the robot's links, the tool and the slider, the table and the
obstacles, the goals as frames, the cable of the current state coloured by
its A_cc (green at 0, red at the task's threshold), and the A_cc curve as a
chart standing beside the table with a marker at the current state. Served,
the page has a state slider, a play button and the same curve in its panel;
saved, the page plays the states back with viser's own time slider and
play button, and needs no network."""

from __future__ import annotations

import contextlib
import io
import socket
import time

import numpy as np

from ..geometry.transforms import matrix_to_quaternion
from .frames import ROBOT_COLOUR, SLIDER_COLOUR, TOOL_COLOUR, Part, ViewData

STATE_SECONDS = 0.05          # playback time per planned state
MAX_PAGE_FRAMES = 400         # a saved page shows at most this many states (evenly spaced)
CAMERA = {"position": (1.45, -1.2, 1.55), "look_at": (0.35, -0.1, 1.05)}
CHART = {"origin": np.array([0.15, -0.72, 0.95]), "width": 0.7, "height": 0.35}   # in the x-z plane


def wxyz(pose: np.ndarray) -> tuple[float, float, float, float]:
    x, y, z, w = matrix_to_quaternion(pose[:3, :3])
    return (w, x, y, z)


def _add_part(scene, name: str, part: Part, colour):
    place = {"position": tuple(part.offset[:3, 3]), "wxyz": wxyz(part.offset)}
    if part.kind == "box":
        return scene.add_box(name, color=colour, dimensions=tuple(part.dims[:3]), **place)
    if part.kind == "cylinder":
        return scene.add_cylinder(name, radius=float(part.dims[0]), height=float(part.dims[1]), color=colour,
                                  **place)
    if part.kind == "sphere":
        return scene.add_icosphere(name, radius=float(part.dims[0]), color=colour, **place)
    if part.vertices is not None and part.faces is not None and len(part.faces):
        return scene.add_mesh_simple(name, vertices=part.vertices.astype(np.float32),
                                     faces=part.faces.astype(np.uint32), color=colour, **place)
    return None


def _add_body(scene, name: str, parts, colour):
    frame = scene.add_frame(name, show_axes=False)
    for k, part in enumerate(parts):
        _add_part(scene, f"{name}/part{k}", part, colour)
    return frame


def _add_fixed(scene, data: ViewData):
    for k, b in enumerate(data.boxes):
        c, s = np.cos(b.get("yaw", 0.0) / 2), np.sin(b.get("yaw", 0.0) / 2)
        place = {"position": tuple(b["center"]), "wxyz": (c, 0.0, 0.0, s), "color": b["colour"]}
        name = f"/cell/{b.get('name', k)}"
        kind = b.get("type", "box")
        if kind == "box":
            scene.add_box(name, dimensions=tuple(b["size"]), **place)
        elif kind == "cylinder":
            scene.add_cylinder(name, radius=b["radius"], height=b["length"], **place)
        else:
            scene.add_icosphere(name, radius=b["radius"], **place)
    for name, pose in data.goals:
        scene.add_frame(f"/goals/{name}", axes_length=0.07, axes_radius=0.004, position=tuple(pose[:3, 3]),
                        wxyz=wxyz(pose))
        scene.add_label(f"/goals/{name}/label", name, position=(0.0, 0.0, 0.03))


def _chart_point(data: ViewData, i, acc):
    top = max(float(np.max(data.acc_deg)), data.threshold_deg, 1e-9)
    x = CHART["origin"][0] + CHART["width"] * np.asarray(i) / max(data.states - 1, 1)
    z = CHART["origin"][2] + CHART["height"] * np.asarray(acc) / top
    return np.stack([x, np.full_like(x, CHART["origin"][1]), z], axis=-1)


def _add_chart(scene, data: ViewData):
    """The A_cc curve against the state index, standing in the x-z plane
    beside the table, with its axes and the threshold."""
    o, w, h = CHART["origin"], CHART["width"], CHART["height"]
    curve = _chart_point(data, np.arange(data.states, dtype=float), data.acc_deg)
    segments = np.stack([curve[:-1], curve[1:]], axis=1) if data.states > 1 else np.stack([curve, curve], 1)
    colours = np.array([data.cable_colour(i) for i in range(max(data.states - 1, 1))], dtype=np.uint8)
    scene.add_line_segments("/acc_chart/curve", segments.astype(np.float32),
                            np.repeat(colours[:, None, :], 2, axis=1), thickness=0.006)
    axes = np.array([[o, o + [w, 0, 0]], [o, o + [0, 0, h]]], dtype=np.float32)
    scene.add_line_segments("/acc_chart/axes", axes, (60, 60, 60), thickness=0.004)
    level = _chart_point(data, np.array([0.0, data.states - 1.0]), np.full(2, data.threshold_deg))
    scene.add_line_segments("/acc_chart/threshold", level[None].astype(np.float32), (220, 40, 40),
                            thickness=0.002)
    scene.add_label("/acc_chart/title", f"A_cc (deg), max {np.max(data.acc_deg):.1f}; threshold "
                                        f"{data.threshold_deg:.0f}", position=tuple(o + [w / 2, 0, h + 0.04]))
    return scene.add_icosphere("/acc_chart/cursor", radius=0.014, color=(20, 20, 20),
                               position=tuple(curve[0]))


class SceneView:
    """The scene's nodes and `show(i)`, which poses them at state i."""

    def __init__(self, server, data: ViewData):
        self.server, self.data = server, data
        scene = server.scene
        server.initial_camera.position = CAMERA["position"]
        server.initial_camera.look_at = CAMERA["look_at"]
        scene.set_up_direction("+z")
        _add_fixed(scene, data)
        self.links = {link: _add_body(scene, f"/robot/{link}", parts, ROBOT_COLOUR)
                      for link, parts in data.links.items()}
        self.tool = _add_body(scene, "/tool", data.tool, TOOL_COLOUR)
        self.slider = _add_body(scene, "/slider", data.slider, SLIDER_COLOUR) if data.slider else None
        self.cursor = _add_chart(scene, data)
        self.cable = None
        self.state = None

    def show(self, i: int) -> None:
        d, scene = self.data, self.server.scene
        for link, frame in self.links.items():
            pose = d.link_poses[link][i]
            frame.position, frame.wxyz = tuple(pose[:3, 3]), wxyz(pose)
        self.tool.position, self.tool.wxyz = tuple(d.tool_poses[i][:3, 3]), wxyz(d.tool_poses[i])
        if self.slider is not None:
            pose = d.slider_poses[i]
            self.slider.visible = pose is not None
            if pose is not None:
                self.slider.position, self.slider.wxyz = tuple(pose[:3, 3]), wxyz(pose)
        points = d.cables[i]
        if len(points) >= 2:
            segments = np.stack([points[:-1], points[1:]], axis=1).astype(np.float32)
            self.cable = scene.add_line_segments("/cable", segments, d.cable_colour(i), thickness=0.008)
        self.cursor.position = tuple(_chart_point(d, float(i), d.acc_deg[i]))
        self.state = i


def page_states(states: int, limit: int = MAX_PAGE_FRAMES) -> list[int]:
    """The states a saved page shows: all, or `limit` evenly spaced ones
    (the first and the last among them)."""
    if states <= limit:
        return list(range(states))
    return sorted(set(np.linspace(0, states - 1, limit).round().astype(int).tolist()))


def _server(port: int, host: str = "127.0.0.1", quiet: bool = False):
    import viser

    if not quiet:
        return viser.ViserServer(host=host, port=port, verbose=False)
    with contextlib.redirect_stdout(io.StringIO()):     # its address banner: a saved page has no server
        return viser.ViserServer(host=host, port=port, verbose=False)


def save_page(data: ViewData, path, port: int = 0) -> list[int]:
    """One self-contained HTML page playing the states back; returns the
    states it shows."""
    server = _server(port or _free_port(), quiet=True)
    try:
        view = SceneView(server, data)
        shown = page_states(data.states)
        view.show(shown[0])
        recording = server.get_scene_serializer()
        step = STATE_SECONDS * data.states / len(shown)
        for i in shown[1:]:
            recording.insert_sleep(step)
            view.show(i)
        recording.insert_sleep(step)
        html = recording.as_html()
    finally:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            server.stop()
    with open(path, "w", encoding="utf-8") as f:
        f.write(html)
    return shown


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _add_controls(server, view: SceneView):
    data = view.data
    gui = server.gui
    gui.add_markdown(f"**{data.name}**: {data.states} states")
    slider = gui.add_slider("state", min=0, max=max(data.states - 1, 1), step=1, initial_value=0)
    playing = gui.add_checkbox("play", initial_value=False)
    button = gui.add_button("play / pause")
    acc = gui.add_number("A_cc (deg)", initial_value=float(data.acc_deg[0]), disabled=True)

    @slider.on_update
    def _(_event):
        i = int(min(max(slider.value, 0), data.states - 1))
        view.show(i)
        acc.value = round(float(data.acc_deg[i]), 3)

    @button.on_click
    def _(_event):
        playing.value = not playing.value

    from viser import uplot

    gui.add_uplot(data=(np.arange(data.states, dtype=float), data.acc_deg.astype(float)),
                  series=(uplot.Series(label="state"), uplot.Series(label="A_cc (deg)", stroke="red", width=2)),
                  title="A_cc against the state", aspect=1.6)
    return slider, playing


def serve(data: ViewData, port: int = 8080, host: str = "127.0.0.1", say=print, stop_after: float | None = None):
    """Serve the scene with a state slider and a play button until
    interrupted (or for `stop_after` seconds)."""
    server = _server(port, host)
    view = SceneView(server, data)
    view.show(0)
    slider, playing = _add_controls(server, view)
    say(f"viewer at http://{host}:{server.get_port()} (Ctrl-C to stop)")
    started = time.monotonic()
    try:
        while stop_after is None or time.monotonic() - started < stop_after:
            time.sleep(STATE_SECONDS)
            if playing.value and data.states > 1:
                slider.value = (int(slider.value) + 1) % data.states
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
