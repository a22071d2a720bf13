"""Video writing: frames checked, a playable file written (MP4 with ffmpeg, else GIF)."""

from __future__ import annotations

import imageio.v2 as imageio
import numpy as np
import pytest

from aerial_print_env.sim.video import VideoWriter


def test_writes_frames(tmp_path) -> None:
    w = VideoWriter(tmp_path / "clip", fps=10)
    for k in range(5):
        w.add(np.full((32, 48, 3), 40 * k, np.uint8))
    path = w.close()
    assert path.exists() and path.suffix in (".mp4", ".gif")
    frames = imageio.mimread(path)
    assert len(frames) == 5


def test_bad_frames_are_refused(tmp_path) -> None:
    w = VideoWriter(tmp_path / "clip")
    with pytest.raises(ValueError, match="uint8"):
        w.add(np.zeros((8, 8), np.float32))
    w.close()
