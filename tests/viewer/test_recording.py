"""The pose recording of a fleet print: the rate, the file, and its reader's errors."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from aerial_print_env.viewer.recording import PoseFileError, PoseRecorder, load_poses


def fake_sim(n: int, t: float) -> SimpleNamespace:
    return SimpleNamespace(time=t, pos=np.full((n, 3), t), quat=np.tile([1.0, 0, 0, 0], (n, 1)), arm=None,
                           arm_angle=np.zeros(n), nozzle=np.zeros((n, 3)),
                           mission=SimpleNamespace(phase=np.zeros(n, int), chunk=np.full(n, -1), log={}))


def test_samples_at_the_rate_and_grows() -> None:
    rec = PoseRecorder(2, hz=10.0, capacity=4)
    for k in range(101):  # 50 Hz steps for 2 s
        rec.record(fake_sim(2, k * 0.02))
    t = rec.arrays()["time"]
    assert len(t) == 21 and np.allclose(np.diff(t), 0.1)
    assert rec.arrays()["position"].shape == (21, 2, 3)


def test_written_by_simulate_and_read_back(run_dir) -> None:
    poses = load_poses(run_dir / "sim" / "poses.npz")
    assert poses.n_uavs == 2 and len(poses.time) > 100
    assert np.allclose(np.diff(poses.time), 0.1, atol=0.021)
    assert set(poses.chunk_id.tolist()) == {0, 1}
    assert np.isfinite(poses.chunk_start[0]) and (poses.phase == 4).any()  # some UAV printed
    assert len(poses.bead_deviation_mm) > 0 and np.all(poses.bead_deviation_mm[np.isfinite(poses.bead_deviation_mm)]
                                                        < 5.0)
    assert poses.index_at(-1.0) == 0 and poses.index_at(1e9) == len(poses.time) - 1


def test_bad_pose_files(tmp_path) -> None:
    bad = tmp_path / "poses.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(PoseFileError, match="not a readable pose recording"):
        load_poses(bad)
    np.savez(bad, time=np.zeros(3))
    with pytest.raises(PoseFileError, match="lacks the arrays"):
        load_poses(bad)


def test_recording_is_bounded_over_a_long_print() -> None:
    """However long the print, at most max_samples are held: every other one is dropped when full
    and the rate halves, so the samples stay evenly spaced over the whole print."""
    rec = PoseRecorder(3, hz=10.0, capacity=4, max_samples=64)
    for k in range(50 * 200 + 1):  # 50 Hz steps for 200 s: 2001 samples at 10 Hz
        rec.record(fake_sim(3, k * 0.02))
        assert rec.count <= 64 and len(rec._arrays["time"]) <= 64
    t = rec.arrays()["time"]
    assert rec.period == pytest.approx(0.1 * 2 ** 5) and 32 <= len(t) <= 64
    assert t[0] == 0.0 and np.allclose(np.diff(t), rec.period, atol=0.021)
    assert 200.0 - t[-1] <= rec.period + 1e-9
    np.testing.assert_allclose(rec.arrays()["position"][:, 0, 0], t, rtol=1e-6)  # the samples kept are whole
