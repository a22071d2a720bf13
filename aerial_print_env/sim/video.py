"""Episode videos with imageio: MP4 when its ffmpeg backend (``imageio-ffmpeg``) is installed, else GIF."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def has_ffmpeg() -> bool:
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return False
    return True


class VideoWriter:
    """Collects RGB frames and writes ``<stem>.mp4`` (or ``<stem>.gif`` without ffmpeg)."""

    def __init__(self, stem: str | Path, fps: float = 20.0) -> None:
        if not fps > 0:
            raise ValueError(f"video fps must be > 0, got {fps!r}")
        import imageio.v2 as imageio

        stem = Path(stem)
        self.fps = float(fps)
        if has_ffmpeg():
            self.path = stem.with_suffix(".mp4")
            self._writer = imageio.get_writer(self.path, fps=self.fps, macro_block_size=8)
        else:
            self.path = stem.with_suffix(".gif")
            self._writer = imageio.get_writer(self.path, mode="I", duration=1000.0 / self.fps, loop=0)
        self.frames = 0

    def add(self, frame: np.ndarray) -> None:
        """Append one (H, W, 3) uint8 frame."""
        frame = np.asarray(frame)
        if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
            raise ValueError(f"a video frame must be (H, W, 3) uint8, got {frame.shape} {frame.dtype}")
        self._writer.append_data(frame)
        self.frames += 1

    def close(self) -> Path:
        self._writer.close()
        return self.path
