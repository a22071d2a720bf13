"""What a fleet print records for the viewer: every UAV's pose, arm and nozzle at a fixed rate.

The simulator steps at ``env.policy_rate_hz`` (50 Hz); the viewer needs far less, so
:class:`PoseRecorder` keeps one sample every ``1 / env.record_hz`` simulated seconds (default 10 Hz)
in preallocated float32 arrays that double when full: a sample is a handful of small array copies,
nothing per physics step. The recording is bounded whatever the print's length: once it holds
``max_samples`` samples it keeps every other one and samples half as often from then on (a 10 h
print of 64 UAVs at 10 Hz would otherwise hold 1.2 GB; it stays at ~200 MB, one sample every 0.6 s).
:meth:`PoseRecorder.save` writes them as ``poses.npz`` (compressed numpy)
with what the viewer cannot recompute cheaply from the other files: each chunk's printed interval
and each bead's deviation from its planned move (mm).
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

POSE_FILE = "poses.npz"
#: arrays of one sample per row (T, ...) and their dtypes
_SAMPLED = {"time": np.float64, "position": np.float32, "quaternion": np.float32, "arm": np.float32,
            "nozzle": np.float32, "phase": np.int8, "chunk": np.int16}


class PoseRecorder:
    """Samples of a fleet of ``n`` UAVs taken every ``1 / hz`` simulated seconds."""

    def __init__(self, n: int, hz: float, capacity: int = 1024, max_samples: int = 1 << 16) -> None:
        if not hz > 0:
            raise ValueError(f"the recording rate must be > 0 Hz, got {hz!r}")
        if max_samples < 2:
            raise ValueError(f"the recording needs max_samples >= 2, got {max_samples!r}")
        self.n, self.period, self.count = n, 1.0 / hz, 0
        self.max_samples = max_samples
        capacity = min(capacity, max_samples)
        self.next_time = 0.0  # the simulated time of the next sample, s
        shapes = {"time": (), "position": (n, 3), "quaternion": (n, 4), "arm": (n,), "nozzle": (n, 3),
                  "phase": (n,), "chunk": (n,)}
        self._arrays = {k: np.zeros((capacity, *shapes[k]), dtype=t) for k, t in _SAMPLED.items()}

    def record(self, sim: Any) -> None:
        """Keep a sample of ``sim`` (a :class:`~aerial_print_env.sim.world.FleetSim`) when one is due."""
        t = sim.time
        if t + 1e-9 < self.next_time:
            return
        a, i = self._arrays, self.count
        if i == self.max_samples:  # full: keep every other sample, sample half as often
            for v in a.values():
                v[: (i + 1) // 2] = v[0:i:2]
            i = self.count = (i + 1) // 2
            self.period *= 2.0
        self.next_time = t + self.period - 1e-9 if t - self.next_time > self.period else self.next_time + self.period
        if i == len(a["time"]):
            for k, v in a.items():
                a[k] = np.concatenate([v, np.zeros_like(v)])[: self.max_samples]
        a["time"][i] = t
        a["position"][i] = sim.pos
        a["quaternion"][i] = sim.quat
        a["arm"][i] = sim.arm_angle
        a["nozzle"][i] = sim.nozzle
        a["phase"][i] = sim.mission.phase
        a["chunk"][i] = sim.mission.chunk
        self.count = i + 1

    def arrays(self) -> dict[str, np.ndarray]:
        """The samples so far, one row each."""
        return {k: v[: self.count] for k, v in self._arrays.items()}

    def save(self, path: str | Path, sim: Any, bead_deviation_mm: np.ndarray | None = None) -> Path:
        """Write the samples, the chunks' printed intervals (s, NaN: not reached) and the beads'
        deviations (mm) as a compressed ``.npz``."""
        path = Path(path)
        log = sim.mission.log
        ids = np.array(sorted(log), dtype=np.int64)
        fleet = sim.config.fleet
        extra = {
            "chunk_id": ids,
            "chunk_start": np.array([log[c].start_s for c in ids], dtype=float),
            "chunk_end": np.array([log[c].done_s if np.isfinite(log[c].done_s) else log[c].end_s for c in ids],
                                  dtype=float),
            "chunk_uav": np.array([log[c].uav for c in ids], dtype=np.int64),
            "rotor_arm": np.float64(fleet.uav.rotor_arm),
            "rotor_radius": np.float64(fleet.uav.rotor_radius),
            "bead_width": np.float64(sim.bead_width),
            "bead_deviation_mm": (np.zeros(0, np.float32) if bead_deviation_mm is None
                                  else np.asarray(bead_deviation_mm, np.float32)),
        }
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("wb") as fh:
            np.savez_compressed(fh, **self.arrays(), **extra)
        return path


@dataclass(frozen=True, eq=False)
class Poses:
    """A recording read back: samples (T rows) of N UAVs and the per-chunk, per-bead extras."""

    time: np.ndarray  # (T,) s
    position: np.ndarray  # (T, N, 3) m
    quaternion: np.ndarray  # (T, N, 4) w x y z
    arm: np.ndarray  # (T, N) rad
    nozzle: np.ndarray  # (T, N, 3) m
    phase: np.ndarray  # (T, N) sim.mission.Phase values
    chunk: np.ndarray  # (T, N) chunk being worked on, -1: none
    chunk_id: np.ndarray
    chunk_start: np.ndarray
    chunk_end: np.ndarray
    chunk_uav: np.ndarray
    rotor_arm: float
    rotor_radius: float
    bead_width: float
    bead_deviation_mm: np.ndarray  # (M,) or empty when not recorded

    @property
    def n_uavs(self) -> int:
        return int(self.position.shape[1]) if self.position.ndim == 3 else 0

    def index_at(self, t: float) -> int:
        """The last sample at or before ``t`` (the first one before the recording starts)."""
        return max(int(np.searchsorted(self.time, t, side="right")) - 1, 0)


class PoseFileError(ValueError):
    """A ``poses.npz`` that cannot be read: the message names the file and what is wrong."""


def load_poses(path: str | Path) -> Poses:
    """Read a recording written by :meth:`PoseRecorder.save`."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise PoseFileError(f"{path}: not a readable pose recording ({exc})") from None
    missing = sorted(set(_SAMPLED) - set(data))
    if missing:
        raise PoseFileError(f"{path}: lacks the arrays {missing}")
    t = len(data["time"])
    if any(len(data[k]) != t for k in _SAMPLED):
        raise PoseFileError(f"{path}: the sampled arrays differ in length")
    empty = np.zeros(0)
    return Poses(**{k: data[k] for k in _SAMPLED},
                 chunk_id=data.get("chunk_id", empty).astype(np.int64),
                 chunk_start=data.get("chunk_start", empty), chunk_end=data.get("chunk_end", empty),
                 chunk_uav=data.get("chunk_uav", empty).astype(np.int64),
                 rotor_arm=float(data.get("rotor_arm", 0.3)), rotor_radius=float(data.get("rotor_radius", 0.15)),
                 bead_width=float(data.get("bead_width", 0.004)),
                 bead_deviation_mm=data.get("bead_deviation_mm", empty).astype(float))
