"""Material deposition: beads laid along the measured nozzle path while the extruder runs.

Beads are points with a volume, kept in growing numpy arrays (never MuJoCo bodies). Along each
UAV's extruding nozzle path a bead is laid every ``spacing`` metres of arc length; its volume is
the material that flowed since the previous bead, so the flow is set by the extruder in time and
the beads by where the nozzle really went: a nozzle that lingers leaves a larger bead. When the
extruder stops, the material still pending is laid as one last bead where extrusion ended, so
the total bead volume always equals the extruded volume.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .kernels import lay_beads

_FIELDS = ("centre", "volume", "time", "chunk", "uav")


class Deposition:
    """The beads of one episode for a fleet of ``n`` UAVs."""

    def __init__(self, n: int, spacing: float, capacity: int = 4096) -> None:
        if not spacing > 0:
            raise ValueError(f"bead spacing must be > 0, got {spacing!r}")
        self.n = n
        self.spacing = float(spacing)
        self._centre = np.zeros((capacity, 3))
        self._volume = np.zeros(capacity)
        self._time = np.zeros(capacity)
        self._chunk = np.zeros(capacity, dtype=np.int32)
        self._uav = np.zeros(capacity, dtype=np.int32)
        self.count = 0
        self.reset()

    def reset(self) -> None:
        """Remove every bead and forget the pending material."""
        self.count = 0
        self.arc = np.zeros(self.n)  # extruded arc length per UAV since the episode began, m
        self.pending = np.zeros(self.n)  # material extruded since that UAV's last bead, m^3
        self.last_pos = np.zeros((self.n, 3))  # where extrusion was last seen, m
        self.last_time = np.zeros(self.n)
        self.last_chunk = np.full(self.n, -1, dtype=np.int32)
        self.extruding = np.zeros(self.n, dtype=bool)
        self._idle = True

    # -- arrays -------------------------------------------------------------------------------
    @property
    def centre(self) -> np.ndarray:
        """Bead centres (M, 3), m."""
        return self._centre[: self.count]

    @property
    def volume(self) -> np.ndarray:
        """Bead volumes (M,), m^3."""
        return self._volume[: self.count]

    @property
    def time(self) -> np.ndarray:
        """Time each bead was laid (M,), s."""
        return self._time[: self.count]

    @property
    def chunk(self) -> np.ndarray:
        """Chunk id of each bead (M,)."""
        return self._chunk[: self.count]

    @property
    def uav(self) -> np.ndarray:
        """Index of the UAV that laid each bead (M,)."""
        return self._uav[: self.count]

    @property
    def idle(self) -> bool:
        """No extruder running and no material pending: a step without flow lays nothing (kept
        up to date by every method that changes either, so that asking costs nothing)."""
        return self._idle

    def _update_idle(self) -> None:
        self._idle = not self.extruding.any() and not (self.pending > 0).any()

    @property
    def total_volume(self) -> float:
        """Material laid as beads so far, m^3."""
        return float(self.volume.sum())

    def _append(self, centre: np.ndarray, volume: np.ndarray, time: np.ndarray, chunk: np.ndarray,
                uav: np.ndarray) -> None:
        m = len(volume)
        if m == 0:
            return
        need = self.count + m
        if need > len(self._volume):
            size = max(need, 2 * len(self._volume))
            for name in _FIELDS:
                old = getattr(self, "_" + name)
                new = np.zeros((size, *old.shape[1:]), dtype=old.dtype)
                new[: self.count] = old[: self.count]
                setattr(self, "_" + name, new)
        sl = slice(self.count, need)
        self._centre[sl] = centre
        self._volume[sl] = volume
        self._time[sl] = time
        self._chunk[sl] = chunk
        self._uav[sl] = uav
        self.count = need

    # -- laying -------------------------------------------------------------------------------
    def lay(self, centre: np.ndarray, volume: np.ndarray, time: np.ndarray, chunk: np.ndarray,
            uav: np.ndarray) -> np.ndarray:
        """Add given beads as they are (e.g. a part printed before the episode); returns their indices."""
        start = self.count
        centre = np.asarray(centre, float).reshape(-1, 3)
        m = len(centre)
        self._append(centre, np.broadcast_to(volume, (m,)), np.broadcast_to(time, (m,)),
                     np.broadcast_to(chunk, (m,)), np.broadcast_to(uav, (m,)))
        return np.arange(start, self.count)

    def deposit(self, positions: np.ndarray, extruded: np.ndarray, chunk: np.ndarray, t0: float,
                dt: float) -> np.ndarray:
        """Lay the beads of K ticks for all UAVs at once; returns the indices of the new beads.

        ``positions`` (K+1, N, 3): nozzle positions at the tick boundaries (row 0 = end of the
        previous call); ``extruded`` (K, N): material extruded during each tick, m^3 (0: off);
        ``chunk`` (K, N): chunk being printed during each tick; ``t0``: time of row 0, ``dt``: tick.
        """
        positions, extruded, chunk = self._checked(positions, extruded, chunk)
        if not extruded.any():
            return self._flush_stopped()
        if not (float(extruded.min()) >= 0.0 and math.isfinite(float(extruded.sum()))):
            raise ValueError("extruded volumes must be finite and >= 0")
        start = self.count
        (centre, vol, when, bead_chunk, bead_uav, self.arc, self.pending, self.last_pos, self.last_time,
         last_chunk, self.extruding) = lay_beads(positions, extruded, chunk.astype(np.int64), float(t0), float(dt),
                                                 self.spacing, self.arc, self.pending, self.last_pos,
                                                 self.last_time, self.last_chunk.astype(np.int64))
        self.last_chunk = last_chunk.astype(np.int32)
        self._append(centre, vol, when, bead_chunk, bead_uav)
        self._update_idle()
        return np.arange(start, self.count)

    def _checked(self, positions: np.ndarray, extruded: np.ndarray, chunk: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The inputs of :meth:`deposit` as arrays, their shapes checked against the fleet."""
        positions = np.asarray(positions, dtype=float)
        extruded = np.asarray(extruded, dtype=float)
        chunk = np.asarray(chunk)
        k, n = extruded.shape
        if positions.shape != (k + 1, n, 3) or chunk.shape != (k, n) or n != self.n:
            raise ValueError(
                f"deposit expects positions (K+1, {self.n}, 3), extruded and chunk (K, {self.n});"
                f" got {positions.shape}, {extruded.shape}, {chunk.shape}"
            )
        return positions, extruded, chunk

    def _flush_stopped(self) -> np.ndarray:
        """Nothing flows: lay only what the extruders that just stopped left; the new bead indices."""
        start = self.count
        stopped = self.pending > 0
        if stopped.any():
            self._flush(np.flatnonzero(stopped))
        self.extruding[:] = False
        self._update_idle()
        return np.arange(start, self.count)

    def _flush(self, uavs: np.ndarray) -> None:
        self._append(self.last_pos[uavs], self.pending[uavs], self.last_time[uavs],
                     self.last_chunk[uavs], uavs)
        self.pending[uavs] = 0.0
        self._update_idle()

    def finish(self) -> np.ndarray:
        """Lay every UAV's pending material as a last bead; returns the indices of the new beads."""
        start = self.count
        todo = np.flatnonzero(self.pending > 0)
        if len(todo):
            self._flush(todo)
        return np.arange(start, self.count)

    # -- output -------------------------------------------------------------------------------
    def save_ply(self, path: str | Path, colors: np.ndarray | None = None) -> Path:
        """Write the beads as a binary PLY point cloud with volume, time, chunk and uav per vertex."""
        return write_beads_ply(path, self.centre, self.volume, self.time, self.chunk, self.uav, colors)


def chunk_colors(chunk: np.ndarray) -> np.ndarray:
    """A distinct RGB colour (uint8) per chunk id, from matplotlib's tab20 cycle."""
    from matplotlib import colormaps

    table = (np.asarray(colormaps["tab20"].colors)[::2].tolist()
             + np.asarray(colormaps["tab20"].colors)[1::2].tolist())
    rgb = (np.asarray(table) * 255).astype(np.uint8)
    return rgb[np.asarray(chunk) % len(rgb)]


def write_beads_ply(path: str | Path, centre: np.ndarray, volume: np.ndarray, time: np.ndarray,
                    chunk: np.ndarray, uav: np.ndarray, colors: np.ndarray | None = None) -> Path:
    """Binary little-endian PLY of bead centres (m) with colour, volume (m^3), time (s), chunk, uav."""
    path = Path(path)
    m = len(volume)
    if colors is None:
        colors = chunk_colors(chunk) if m else np.zeros((0, 3), dtype=np.uint8)
    dtype = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"),
                      ("blue", "u1"), ("volume", "<f8"), ("time", "<f8"), ("chunk", "<i4"),
                      ("uav", "<i4")])
    rows = np.zeros(m, dtype=dtype)
    if m:
        rows["x"], rows["y"], rows["z"] = centre[:, 0], centre[:, 1], centre[:, 2]
        rows["red"], rows["green"], rows["blue"] = colors[:, 0], colors[:, 1], colors[:, 2]
        rows["volume"], rows["time"], rows["chunk"], rows["uav"] = volume, time, chunk, uav
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        "comment aerial_print_env beads: centres in m, volume in m^3, time in s\n"
        f"element vertex {m}\n"
        "property float x\nproperty float y\nproperty float z\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        "property double volume\nproperty double time\nproperty int chunk\nproperty int uav\n"
        "end_header\n"
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as fh:
        fh.write(header.encode("ascii"))
        fh.write(rows.tobytes())
    return path


def read_beads_ply(path: str | Path) -> dict[str, np.ndarray]:
    """Read a PLY written by :func:`write_beads_ply` back into arrays (centre, volume, time, chunk, uav)."""
    data = Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii")
    m = int(next(line.split()[2] for line in header.splitlines() if line.startswith("element vertex")))
    dtype = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"),
                      ("blue", "u1"), ("volume", "<f8"), ("time", "<f8"), ("chunk", "<i4"),
                      ("uav", "<i4")])
    rows = np.frombuffer(data[end:], dtype=dtype, count=m)
    return {
        "centre": np.stack([rows["x"], rows["y"], rows["z"]], axis=1).astype(float),
        "volume": rows["volume"].copy(),
        "time": rows["time"].copy(),
        "chunk": rows["chunk"].copy(),
        "uav": rows["uav"].copy(),
        "color": np.stack([rows["red"], rows["green"], rows["blue"]], axis=1),
    }
