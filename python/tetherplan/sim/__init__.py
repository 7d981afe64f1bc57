"""Replay of result files in PyBullet with a simulated cable (SPEC §10):
`simulate_result` runs a result and writes its report and animation."""

from __future__ import annotations

import json
from pathlib import Path

from .render import Camera, Recorder, frame_states, write_gif, write_mp4
from .replay import REPORT_FORMAT, TIMING_KEYS, SimFault, SimSettings, simulate

__all__ = ["simulate", "simulate_result", "SimSettings", "SimFault", "Camera", "REPORT_FORMAT", "TIMING_KEYS",
           "without_timing"]


def simulate_result(result: dict, *, gif=None, mp4=None, report=None, settings: SimSettings | None = None,
                    camera: Camera | None = None, progress=None, gui: bool = False, trajectory: dict | None = None) -> dict:
    """Replay `result` (on the clock of `trajectory`, a
    `tetherplan.trajectory/1` dict, when given); write the report (JSON) and the frames (GIF, MP4)
    where asked. Returns the report, with the render time per frame in its
    timing."""
    recorder = {}

    def record(replay):
        recorder["r"] = Recorder(replay.p, replay.client, camera)
        wanted = frame_states(len(result["states"]))

        def on_state(i):
            if i in wanted:
                recorder["r"].capture()
        return on_state

    out = simulate(result, settings, progress=progress, record=record if (gif or mp4) else None, gui=gui,
                   trajectory=trajectory)
    if recorder:
        frames = recorder["r"].frames
        out["timing"]["frames"] = len(frames)
        out["timing"]["render_seconds_per_frame"] = (round(recorder["r"].seconds_per_frame, 4)
                                                     if frames else None)
        if frames and gif:
            write_gif(frames, gif)
        if frames and mp4:
            write_mp4(frames, mp4)
    if report:
        path = Path(report)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(out, indent=1) + "\n")
    return out


def without_timing(report: dict) -> dict:
    """The report with its timing removed, for determinism checks."""
    return {k: v for k, v in report.items() if k not in TIMING_KEYS}
