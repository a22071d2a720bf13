"""Material deposition: beads laid along the measured nozzle path while the extruder runs.

Beads are points with a volume, kept in growing numpy arrays (never MuJoCo bodies). Along each
UAV's extruding nozzle path a bead is laid every ``spacing`` metres of arc length; its volume is
the material that flowed since the previous bead, so the flow is set by the extruder in time and
the beads by where the nozzle really went: a nozzle that lingers leaves a larger bead. When the
extruder stops, the material still pending is laid as one last bead where extrusion ended, so
the total bead volume always equals the extruded volume.

Each bead also carries its *correspondence*: where the reference was along the chunk's extrusion
path (arc length, :data:`~aerial_print_env.sim.references.PATH_S`) when its material left the
nozzle, so that it is measured against the G-code it was meant to be (NaN: not known), and, once
the :class:`~aerial_print_env.sim.support.SupportMap` has settled it, how far it fell (``drop``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numba import njit

_FIELDS = ("centre", "volume", "time", "chunk", "uav", "ref", "drop", "unsupported")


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
        self._ref = np.full(capacity, np.nan)
        self._drop = np.zeros(capacity)
        self._unsupported = np.zeros(capacity, dtype=bool)
        self.count = 0
        self.reset()

    def reset(self) -> None:
        """Remove every bead and forget the pending material."""
        self.count = 0
        self.arc = np.zeros(self.n)  # extruded arc length per UAV since the episode began, m
        self.pending = np.zeros(self.n)  # material extruded since that UAV's last bead, m^3
        self.last_pos = np.zeros((self.n, 3))  # where extrusion was last seen, m
        self.last_time = np.zeros(self.n)
        self.last_chunk = np.full(self.n, -1, dtype=np.int64)
        self.last_ref = np.full(self.n, np.nan)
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
    def ref(self) -> np.ndarray:
        """Where the reference was along the chunk's extrusion path when each bead was laid (M,), m (NaN: unknown)."""
        return self._ref[: self.count]

    @property
    def drop(self) -> np.ndarray:
        """How far each bead fell onto what supports it (M,), m (0 until settled; see ``sim.support``)."""
        return self._drop[: self.count]

    @property
    def unsupported(self) -> np.ndarray:
        """Whether each bead fell further than the support tolerance (M,) (False until settled)."""
        return self._unsupported[: self.count]

    def rows(self, start: int) -> tuple[np.ndarray, ...]:
        """Views of the beads from index ``start`` on: centres (M, 3), volumes, UAVs, and their
        fall and unsupported flag to be written in place (the support's settling of new beads)."""
        sl = slice(start, self.count)
        return self._centre[sl], self._volume[sl], self._uav[sl], self._drop[sl], self._unsupported[sl]

    def set_support(self, beads: np.ndarray, drop: np.ndarray, unsupported: np.ndarray) -> None:
        """Record how the given beads settled (:class:`~aerial_print_env.sim.support.SupportMap`)."""
        self._drop[beads] = drop
        self._unsupported[beads] = unsupported

    @property
    def idle(self) -> bool:
        """No extruder running and no material pending: a step without flow lays nothing (kept
        up to date by every method that changes either, so that asking costs nothing)."""
        return self._idle

    def _update_idle(self) -> None:
        self._idle = is_idle(self.extruding, self.pending)

    @property
    def total_volume(self) -> float:
        """Material laid as beads so far, m^3."""
        return float(self.volume.sum())

    def _append(self, centre: np.ndarray, volume: np.ndarray, time: np.ndarray, chunk: np.ndarray,
                uav: np.ndarray, ref: np.ndarray | float = np.nan) -> None:
        m = len(volume)
        if m == 0:
            return
        need = self.count + m
        if need > len(self._volume):
            size = max(need, 2 * len(self._volume))
            for name in _FIELDS:
                old = getattr(self, "_" + name)
                new = np.full((size, *old.shape[1:]), np.nan if name == "ref" else 0, dtype=old.dtype)
                new[: self.count] = old[: self.count]
                setattr(self, "_" + name, new)
        sl = slice(self.count, need)
        self._centre[sl] = centre
        self._volume[sl] = volume
        self._time[sl] = time
        self._chunk[sl] = chunk
        self._uav[sl] = uav
        self._ref[sl] = ref
        self._drop[sl] = 0.0
        self._unsupported[sl] = False
        self.count = need

    # -- laying -------------------------------------------------------------------------------
    def lay(self, centre: np.ndarray, volume: np.ndarray, time: np.ndarray, chunk: np.ndarray,
            uav: np.ndarray, ref: np.ndarray | float = np.nan) -> np.ndarray:
        """Add given beads as they are (e.g. a part printed before the episode); returns their indices."""
        start = self.count
        centre = np.asarray(centre, float).reshape(-1, 3)
        m = len(centre)
        self._append(centre, np.broadcast_to(volume, (m,)), np.broadcast_to(time, (m,)),
                     np.broadcast_to(chunk, (m,)), np.broadcast_to(uav, (m,)), np.broadcast_to(ref, (m,)))
        return np.arange(start, self.count)

    def deposit(self, positions: np.ndarray, extruded: np.ndarray, chunk: np.ndarray, t0: float,
                dt: float, ref: np.ndarray | None = None) -> np.ndarray:
        """Lay the beads of K ticks for all UAVs at once; returns the indices of the new beads.

        ``positions`` (K+1, N, 3): nozzle positions at the tick boundaries (row 0 = end of the
        previous call); ``extruded`` (K, N): material extruded during each tick, m^3 (0: off);
        ``chunk`` (K, N): chunk being printed during each tick; ``t0``: time of row 0, ``dt``: tick;
        ``ref`` (K, N): the reference's extrusion-path position at each tick, m (None: unknown).
        """
        positions, extruded, chunk = self._checked(positions, extruded, chunk)
        flow = extrusion_state(extruded)
        if flow == 0:
            return self._flush_stopped()
        if flow < 0:
            raise ValueError("extruded volumes must be finite and >= 0")
        start = self.count
        ref = np.full(extruded.shape, np.nan) if ref is None else np.asarray(ref, dtype=np.float64)
        if ref.shape != extruded.shape:
            raise ValueError(f"deposit expects ref of shape {extruded.shape}, got {ref.shape}")
        (centre, vol, when, bead_chunk, bead_uav, bead_ref, self.arc, self.pending, self.last_pos, self.last_time,
         last_chunk, self.last_ref, self.extruding) = lay_beads(
            positions, extruded, np.asarray(chunk, dtype=np.int64), ref, float(t0), float(dt), self.spacing, self.arc,
            self.pending, self.last_pos, self.last_time, self.last_chunk, self.last_ref)
        self.last_chunk = last_chunk
        self._append(centre, vol, when, bead_chunk, bead_uav, bead_ref)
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
                     self.last_chunk[uavs], uavs, self.last_ref[uavs])
        self.pending[uavs] = 0.0
        self._update_idle()

    def finish(self, uavs: np.ndarray | list[int] | None = None) -> np.ndarray:
        """Lay the pending material of ``uavs`` (default: every UAV) as a last bead each, and stop
        their extruders; returns the indices of the new beads."""
        start = self.count
        sel = np.zeros(self.n, bool)
        if uavs is None:
            sel[:] = True
        else:
            sel[np.asarray(uavs, dtype=np.int64)] = True
        todo = np.flatnonzero(sel & (self.pending > 0))
        if len(todo):
            self._flush(todo)
        if uavs is not None:
            self.extruding[sel] = False
            self._update_idle()
        return np.arange(start, self.count)

    # -- output -------------------------------------------------------------------------------
    def save_ply(self, path: str | Path, colors: np.ndarray | None = None) -> Path:
        """Write the beads as a binary PLY point cloud with volume, time, chunk, uav, reference and drop per vertex."""
        return write_beads_ply(path, self.centre, self.volume, self.time, self.chunk, self.uav, colors,
                               ref=self.ref, drop=self.drop, unsupported=self.unsupported)


def chunk_colors(chunk: np.ndarray) -> np.ndarray:
    """A distinct RGB colour (uint8) per chunk id, from matplotlib's tab20 cycle."""
    from matplotlib import colormaps

    table = (np.asarray(colormaps["tab20"].colors)[::2].tolist()
             + np.asarray(colormaps["tab20"].colors)[1::2].tolist())
    rgb = (np.asarray(table) * 255).astype(np.uint8)
    return rgb[np.asarray(chunk) % len(rgb)]


#: the vertex layout of ``beads.ply`` (binary little endian), one named field per bead property
PLY_FIELDS: tuple[tuple[str, str, str], ...] = (
    ("x", "<f4", "float"), ("y", "<f4", "float"), ("z", "<f4", "float"),
    ("red", "u1", "uchar"), ("green", "u1", "uchar"), ("blue", "u1", "uchar"),
    ("volume", "<f8", "double"), ("time", "<f8", "double"), ("chunk", "<i4", "int"), ("uav", "<i4", "int"),
    ("ref", "<f8", "double"), ("drop", "<f8", "double"), ("unsupported", "u1", "uchar"),
)
_PLY_TYPES = {"float": "<f4", "double": "<f8", "uchar": "u1", "int": "<i4", "uint": "<u4", "short": "<i2",
              "ushort": "<u2", "char": "i1", "float32": "<f4", "float64": "<f8", "int32": "<i4", "uint8": "u1"}


def write_beads_ply(path: str | Path, centre: np.ndarray, volume: np.ndarray, time: np.ndarray,
                    chunk: np.ndarray, uav: np.ndarray, colors: np.ndarray | None = None,
                    ref: np.ndarray | None = None, drop: np.ndarray | None = None,
                    unsupported: np.ndarray | None = None) -> Path:
    """Binary little-endian PLY of bead centres (m) with colour, volume (m^3), time (s), chunk, uav,
    reference path position (m, NaN: unknown), drop onto the support (m) and the unsupported flag."""
    path = Path(path)
    m = len(volume)
    if colors is None:
        colors = chunk_colors(chunk) if m else np.zeros((0, 3), dtype=np.uint8)
    rows = np.zeros(m, dtype=np.dtype([(n, t) for n, t, _ in PLY_FIELDS]))
    if m:
        rows["x"], rows["y"], rows["z"] = centre[:, 0], centre[:, 1], centre[:, 2]
        rows["red"], rows["green"], rows["blue"] = colors[:, 0], colors[:, 1], colors[:, 2]
        rows["volume"], rows["time"], rows["chunk"], rows["uav"] = volume, time, chunk, uav
        rows["ref"] = np.nan if ref is None else ref
        rows["drop"] = 0.0 if drop is None else drop
        rows["unsupported"] = 0 if unsupported is None else np.asarray(unsupported, bool)
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        "comment aerial_print_env beads: centres in m, volume in m^3, time in s, ref (path position) and drop in m\n"
        f"element vertex {m}\n"
        + "".join(f"property {kind} {name}\n" for name, _, kind in PLY_FIELDS)
        + "end_header\n"
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as fh:
        fh.write(header.encode("ascii"))
        fh.write(rows.tobytes())
    return path


class BeadFileError(ValueError):
    """A beads PLY file that cannot be read: the message names the file and what is wrong."""


def read_beads_ply(path: str | Path) -> dict[str, np.ndarray]:
    """Read a PLY written by :func:`write_beads_ply` (this or an earlier layout) back into arrays:
    centre, volume, time, chunk, uav, color, and ref, drop, unsupported (defaults when absent)."""
    path = Path(path)
    data = path.read_bytes()
    marker = b"end_header\n"
    if not data.startswith(b"ply\n") or marker not in data:
        raise BeadFileError(f"{path}: not a PLY file (no 'ply' magic or no end_header)")
    end = data.index(marker) + len(marker)
    header = data[:end].decode("ascii", errors="replace")
    if "binary_little_endian" not in header:
        raise BeadFileError(f"{path}: expected a binary little-endian PLY")
    try:
        m = int(next(line.split()[2] for line in header.splitlines() if line.startswith("element vertex")))
    except (StopIteration, IndexError, ValueError):
        raise BeadFileError(f"{path}: no 'element vertex N' line in the header") from None
    fields = []
    for line in header.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0] == "property":
            if parts[1] not in _PLY_TYPES:
                raise BeadFileError(f"{path}: unsupported PLY property type {parts[1]!r}")
            fields.append((parts[2], _PLY_TYPES[parts[1]]))
    dtype = np.dtype(fields)
    need = m * dtype.itemsize
    if len(data) - end < need:
        raise BeadFileError(f"{path}: truncated: the header promises {m} beads ({need} bytes), the file holds"
                            f" {len(data) - end} bytes after it")
    rows = np.frombuffer(data[end:], dtype=dtype, count=m)
    names = set(dtype.names or ())
    missing = {"x", "y", "z", "volume", "time", "chunk", "uav"} - names
    if missing:
        raise BeadFileError(f"{path}: lacks the bead properties {sorted(missing)}")
    zeros = np.zeros(m)
    return {
        "centre": np.stack([rows["x"], rows["y"], rows["z"]], axis=1).astype(float),
        "volume": rows["volume"].astype(float),
        "time": rows["time"].astype(float),
        "chunk": rows["chunk"].astype(np.int64),
        "uav": rows["uav"].astype(np.int64),
        "color": (np.stack([rows["red"], rows["green"], rows["blue"]], axis=1) if "red" in names
                  else np.zeros((m, 3), np.uint8)),
        "ref": rows["ref"].astype(float) if "ref" in names else np.full(m, np.nan),
        "drop": rows["drop"].astype(float) if "drop" in names else zeros,
        "unsupported": rows["unsupported"].astype(bool) if "unsupported" in names else np.zeros(m, bool),
    }


@njit("int64(float64[:, :])", cache=True, nogil=True)
def extrusion_state(extruded):  # noqa: ANN001, ANN201
    """What the extruded volumes (K, N) of a deposit hold: 0 nothing flows (every value 0), -1 a
    value below 0 or not finite (or a non-finite sum), 1 a valid flow."""
    flows, valid, total = False, True, 0.0
    for t in range(extruded.shape[0]):
        for i in range(extruded.shape[1]):
            x = extruded[t, i]
            if x != 0.0:  # NaN too
                flows = True
            if not (x >= 0.0 and math.isfinite(x)):
                valid = False
            total += x
    if not flows:
        return 0
    return 1 if valid and math.isfinite(total) else -1


@njit("boolean(boolean[:], float64[:])", cache=True, nogil=True)
def is_idle(extruding, pending):  # noqa: ANN001, ANN201
    """No extruder running and no material pending."""
    for i in range(extruding.shape[0]):
        if extruding[i] or pending[i] > 0:
            return False
    return True


@njit("Tuple((float64[:, :], float64[:], float64[:], int64[:], int64[:], float64[:], float64[:], float64[:],"
      " float64[:, :], float64[:], int64[:], float64[:], boolean[:]))(float64[:, :, :], float64[:, :], int64[:, :],"
      " float64[:, :], float64, float64, float64, float64[:], float64[:], float64[:, :], float64[:], int64[:],"
      " float64[:])", cache=True, nogil=True)
def lay_beads(positions, extruded, chunk, ref, t0, dt, spacing, arc, pending, last_pos, last_time,  # noqa: ANN001, ANN201
              last_chunk, last_ref):  # noqa: ANN001
    """The beads of K ticks for N UAVs (:meth:`aerial_print_env.sim.deposition.Deposition.deposit`):
    a bead every ``spacing`` m of extruding arc length, located by linear interpolation within its
    tick, its volume the material that flowed since the previous bead, its reference ``ref`` (K, N:
    where the reference was along the extrusion path, :data:`~aerial_print_env.sim.references.PATH_S`)
    interpolated like its centre; then, for the UAVs whose extruder stopped, one bead with the
    pending material where extrusion ended. Returns the new beads (centre, volume, time, chunk,
    uav, ref; by UAV, then in order), and the new arc, pending material, last extrusion position,
    time, chunk and reference, and extruder state per UAV. The same
    arithmetic, in the same order, as the vectorised numpy formulation it replaced."""
    k, n = extruded.shape
    seg = np.zeros((k, n))
    cum_arc = np.empty((k, n))
    cum_vol = np.empty((k, n))
    for i in range(n):
        c, v = 0.0, 0.0
        for t in range(k):
            if extruded[t, i] > 0:
                d0 = positions[t + 1, i, 0] - positions[t, i, 0]
                d1 = positions[t + 1, i, 1] - positions[t, i, 1]
                d2 = positions[t + 1, i, 2] - positions[t, i, 2]
                seg[t, i] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            c += seg[t, i]
            v += extruded[t, i]
            cum_arc[t, i] = arc[i] + c
            cum_vol[t, i] = v
    first = np.empty(n, np.int64)
    counts = np.empty(n, np.int64)
    total = 0
    span = -np.inf
    for i in range(n):
        first[i], counts[i] = 0, 0
        if math.isfinite(arc[i]) and math.isfinite(cum_arc[k - 1, i]):  # a non-finite path lays nothing
            first[i] = np.int64(math.floor(arc[i] / spacing)) + 1
            counts[i] = max(np.int64(math.floor(cum_arc[k - 1, i] / spacing)) - first[i] + 1, 0)
            span = max(span, cum_arc[k - 1, i])
        total += counts[i]
    span = span + spacing + 1.0
    stopped = np.zeros(n, np.bool_)
    new_pending = np.empty(n)
    for i in range(n):
        new_pending[i] = pending[i] + cum_vol[k - 1, i]
    m = 0
    centre = np.empty((total + n, 3))
    volume = np.empty(total + n)
    when = np.empty(total + n)
    bead_chunk = np.empty(total + n, np.int64)
    bead_uav = np.empty(total + n, np.int64)
    bead_ref = np.empty(total + n)
    for i in range(n):
        prev = 0.0
        vol_abs = 0.0
        for b in range(counts[i]):
            a = (first[i] + b) * spacing
            key = a + span * i
            t = 0  # first tick whose (keyed) cumulative arc reaches the bead's
            while t < k and cum_arc[t, i] + span * i < key:
                t += 1
            t = min(t, k - 1)
            seg_b = seg[t, i]
            before = cum_arc[t, i] - seg_b
            frac = min(max((a - before) / (seg_b if seg_b > 0 else 1.0), 0.0), 1.0)
            for j in range(3):
                centre[m, j] = positions[t, i, j] + frac * (positions[t + 1, i, j] - positions[t, i, j])
            vol_before = cum_vol[t - 1, i] if t > 0 else 0.0
            vol_abs = pending[i] + vol_before + frac * extruded[t, i]
            volume[m] = vol_abs - prev
            prev = vol_abs
            when[m] = t0 + (t + frac) * dt
            # ref[t] is the reference at the start of tick t: carry it on over the tick at its rate
            r0 = ref[t - 1, i] if t > 0 else last_ref[i]
            rate = ref[t, i] - r0 if math.isfinite(r0) and abs(ref[t, i] - r0) < spacing else 0.0
            bead_ref[m] = ref[t, i] + frac * rate
            bead_chunk[m] = chunk[t, i]
            bead_uav[m] = i
            m += 1
        if counts[i] > 0:
            new_pending[i] = pending[i] + cum_vol[k - 1, i] - vol_abs
    new_arc = cum_arc[k - 1].copy()
    lp, lt, lc, lr = last_pos.copy(), last_time.copy(), last_chunk.copy(), last_ref.copy()
    extruding = np.empty(n, np.bool_)
    for i in range(n):
        last_on = -1
        for t in range(k):
            if extruded[t, i] > 0:
                last_on = t
        if last_on >= 0:
            for j in range(3):
                lp[i, j] = positions[last_on + 1, i, j]
            lt[i] = t0 + (last_on + 1) * dt
            lc[i] = chunk[last_on, i]
        if k > 0:
            lr[i] = ref[k - 1, i]
        extruding[i] = extruded[k - 1, i] > 0
        stopped[i] = not extruding[i] and new_pending[i] > 0
    for i in range(n):  # flush the extruders that stopped: one bead with what is pending
        if stopped[i]:
            for j in range(3):
                centre[m, j] = lp[i, j]
            volume[m], when[m], bead_chunk[m], bead_uav[m], bead_ref[m] = new_pending[i], lt[i], lc[i], i, lr[i]
            new_pending[i] = 0.0
            m += 1
    return (centre[:m], volume[:m], when[:m], bead_chunk[:m], bead_uav[:m], bead_ref[:m], new_arc, new_pending, lp,
            lt, lc, lr, extruding)
