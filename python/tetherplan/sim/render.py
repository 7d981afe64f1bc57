"""Frames of a replay, rendered headless by PyBullet's TinyRenderer from a
fixed camera in front of the robot that shows both arms, the tool and the
cable, written as a GIF (Pillow) or an MP4 (imageio with its ffmpeg)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import TaskError


@dataclass
class Camera:
    eye: tuple = (1.45, -0.85, 1.70)
    target: tuple = (0.40, 0.0, 1.25)
    up: tuple = (0.0, 0.0, 1.0)
    fov_deg: float = 45.0
    width: int = 320
    height: int = 240


MAX_FRAMES = 150      # a GIF of a benchmark stays well under 10 MB
FRAME_RATE = 10       # frames per second of the output


def frame_states(count: int, max_frames: int = MAX_FRAMES) -> set[int]:
    """The states to render: evenly spread, the first and last included."""
    if count <= 0:
        return set()
    return {int(i) for i in np.unique(np.round(np.linspace(0, count - 1, min(count, max_frames))))}


class Recorder:
    def __init__(self, p, client: int, camera: Camera | None = None):
        self.p, self.client, self.camera = p, client, camera or Camera()
        c = self.camera
        self.view = p.computeViewMatrix(list(c.eye), list(c.target), list(c.up), physicsClientId=client)
        self.projection = p.computeProjectionMatrixFOV(c.fov_deg, c.width / c.height, 0.05, 10.0,
                                                       physicsClientId=client)
        self.frames: list[np.ndarray] = []
        self.seconds = 0.0

    def capture(self) -> None:
        import time

        started = time.perf_counter()
        c = self.camera
        _, _, rgba, _, _ = self.p.getCameraImage(c.width, c.height, self.view, self.projection,
                                                 renderer=self.p.ER_TINY_RENDERER, physicsClientId=self.client)
        self.frames.append(np.asarray(rgba, dtype=np.uint8).reshape(c.height, c.width, 4)[:, :, :3].copy())
        self.seconds += time.perf_counter() - started

    @property
    def seconds_per_frame(self) -> float | None:
        return self.seconds / len(self.frames) if self.frames else None


def write_gif(frames, path, fps: int = FRAME_RATE) -> Path:
    from PIL import Image

    if not frames:
        raise ValueError("no frames to write")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    images = [Image.fromarray(f).convert("P", palette=Image.Palette.ADAPTIVE, colors=128) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0, optimize=True)
    return path


def write_mp4(frames, path, fps: int = FRAME_RATE) -> Path:
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise TaskError("MP4 output needs imageio and imageio-ffmpeg: pip install 'tetherplan[sim]'") from None
    if not frames:
        raise ValueError("no frames to write")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # H.264 wants even sizes; the default camera's are.
    with imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=8) as writer:
        for f in frames:
            writer.append_data(f)
    return path
