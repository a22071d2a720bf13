"""Chunks' print tracks built or loaded one at a time, when a UAV needs them, and cached on disk per chunk.

A whole print's tracks do not fit in memory for a large structure (a shelter's 157 chunks are
~1.4 GB of float32 rows), and most of them are needed only for a few minutes of a many-hour
print. A :class:`TrackStore` is a read-only mapping chunk id -> :class:`Track` that builds a
chunk's track (:func:`print_track`) on first use, writes it to its folder (one ``.npy`` per
chunk, named by the content hash of the chunk's toolpath and of every setting that shapes the
track) and otherwise loads it from there; it keeps no track in memory. What the mission needs of
every chunk before it flies (the track's length, first and last body points, highest body point)
is its :class:`TrackSummary`, a few numbers kept in memory and on disk beside the track.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import Config
from ..config.schema import to_mapping
from ..slicing.toolpath import Toolpath
from .references import BODY, DTYPE, WIDTH, Track, print_track, print_track_rows, print_track_top

TRACK_VERSION = 1  #: bump when print_track's rows change for the same inputs
TRACK_CACHE_BYTES = 8 * 1024**3  #: the track files kept on disk at most (the least recently used go first)


@dataclass(frozen=True)
class TrackSummary:
    """What the mission needs of a chunk's track before flying it: its rows, the body's first and
    last reference points (m, as stored: float32 values) and the highest body reference (m)."""

    rows: int
    start_body: tuple[float, float, float]
    end_body: tuple[float, float, float]
    top: float

    @classmethod
    def of(cls, track: Track) -> "TrackSummary":
        r = track.rows
        return cls(len(r), tuple(float(x) for x in r[0, BODY]), tuple(float(x) for x in r[-1, BODY]),
                   float(r[:, BODY.start + 2].max()))


class Summaries(Mapping[int, TrackSummary]):
    """Chunk id -> :class:`TrackSummary`, each looked up when first asked for (a store's own, from
    its file once cached, else from the track), so that a mission's setup builds no track."""

    def __init__(self, tracks: Mapping[int, Track]) -> None:
        self.tracks = tracks
        self._got: dict[int, TrackSummary] = {}

    def __getitem__(self, cid: int) -> TrackSummary:
        if cid not in self._got:
            t = self.tracks
            self._got[cid] = t.summary(cid) if isinstance(t, TrackStore) else TrackSummary.of(t[cid])
        return self._got[cid]

    def __iter__(self) -> Iterator[int]:
        return iter(self.tracks)

    def __len__(self) -> int:
        return len(self.tracks)


def highest_body(tracks: Mapping[int, Track]) -> float:
    """The highest body reference over every chunk's print track (m): for a store, the bound of
    :func:`~aerial_print_env.sim.references.print_track_top` from each toolpath (no track built;
    exact for an arm hanging straight down), else each track's own."""
    if isinstance(tracks, TrackStore):
        return max(print_track_top(tp, tracks.config) for tp in tracks.toolpaths.values())
    return max(TrackSummary.of(t).top for t in tracks.values())


def start_bounds(tracks: Mapping[int, Track], cid: int) -> tuple[np.ndarray, float, float]:
    """Where chunk ``cid``'s print track starts, without building it: a point (x, y) and how far the
    body may start from it horizontally (m), and the lowest it may start (m). For a store: the
    toolpath's first point, the arm's length, and the approach height (the body is above the nozzle,
    which starts at rest at approach height); else the track's own start, exactly."""
    if isinstance(tracks, TrackStore):
        tp, cfg = tracks.toolpaths[cid], tracks.config
        arm = cfg.fleet.arm
        safe_z = max(float(tp.start[:, 2].max()), float(tp.end[:, 2].max())) + cfg.flight.approach_height
        return np.asarray(tp.start[0, :2], float), arm.length_to_joint + arm.length_to_nozzle, safe_z
    start = np.asarray(tracks[cid].rows[0, BODY], float)
    return start[:2], 0.0, float(start[2])


def track_rows(tracks: Mapping[int, Track], cid: int) -> int:
    """Chunk ``cid``'s print track's rows: for a store, from the reference's timing (no track built,
    the same count), else the track's own."""
    if isinstance(tracks, TrackStore):
        return print_track_rows(tracks.toolpaths[cid], tracks.config, tracks.dt, chunk=cid)
    return len(tracks[cid])


def track_key(toolpath: Toolpath, config: Config, dt: float) -> str:
    """The content hash of what a chunk's print track depends on: the toolpath, the fleet, flight and
    slicer settings, the controller period and the scenario's effective arm mode."""
    h = hashlib.sha256()
    for f in ("start", "end", "volume", "feed", "layer", "kind", "tool_axis"):
        h.update(np.ascontiguousarray(getattr(toolpath, f)).tobytes())
    parts = {"version": TRACK_VERSION, "fleet": to_mapping(config.fleet), "flight": to_mapping(config.flight),
             "slicer": to_mapping(config.slicer), "dt": dt,
             "arm_mode": config.scenario.effective_arm_mode(config.fleet.arm.mode)}
    h.update(json.dumps(parts, sort_keys=True, default=str).encode())
    return h.hexdigest()[:24]


class TrackStore(Mapping[int, Track]):
    """Chunk id -> print track, built (:func:`print_track`) or loaded from ``folder``, the last
    ``keep`` of them kept in memory (``folder`` None: every track built is kept in memory, nothing
    is written). Pickled, it holds the toolpaths, the config and the summaries, never a track."""

    def __init__(self, toolpaths: Mapping[int, Toolpath], config: Config, dt: float,
                 folder: str | Path | None, keep: int = 2) -> None:
        self.toolpaths = dict(toolpaths)
        self.config = config
        self.dt = dt
        self.folder = None if folder is None else Path(folder)
        self.keys = {cid: track_key(tp, config, dt) for cid, tp in self.toolpaths.items()}
        self._summary: dict[int, TrackSummary] = {}
        self.keep = keep
        self._recent: dict[int, Track] = {}  # the last tracks handed out, newest last
        self.built = 0  # tracks built (not loaded) by this store, for tests and reports
        self.loaded = 0  # tracks read from the folder
        if self.folder is not None:
            prune(self.folder)

    # -- mapping -------------------------------------------------------------------------------
    def __getitem__(self, cid: int) -> Track:
        if cid not in self.toolpaths:
            raise KeyError(cid)
        if cid in self._recent:
            self._recent[cid] = self._recent.pop(cid)
            return self._recent[cid]
        track = self._fetch(cid)
        self._recent[cid] = track
        while self.folder is not None and len(self._recent) > self.keep:
            del self._recent[next(iter(self._recent))]
        return track

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_recent": {}}

    def _fetch(self, cid: int) -> Track:
        path = self._path(cid)
        if path is not None and path.is_file():
            try:
                rows = np.load(path, allow_pickle=False)
                if rows.dtype == DTYPE and rows.ndim == 2 and rows.shape[1] == WIDTH and len(rows):
                    self.loaded += 1
                    _touch(path)
                    track = Track(rows)
                    self._summary.setdefault(cid, TrackSummary.of(track))
                    return track
            except (OSError, ValueError, EOFError):
                pass  # a broken file is rebuilt below
        track = print_track(self.toolpaths[cid], self.config, self.dt, chunk=cid)
        self.built += 1
        summary = TrackSummary.of(track)
        self._summary[cid] = summary
        if path is not None:
            _write_npy(path, track.rows)
            _write_text(path.with_suffix(".json"), json.dumps(summary.__dict__))
        return track

    def __iter__(self) -> Iterator[int]:
        return iter(sorted(self.toolpaths))

    def __len__(self) -> int:
        return len(self.toolpaths)

    def __contains__(self, cid: object) -> bool:
        return cid in self.toolpaths

    # -- summaries -----------------------------------------------------------------------------
    def summary(self, cid: int) -> TrackSummary:
        """The chunk's summary: from memory, else its file, else by building (and caching) its track."""
        if cid in self._summary:
            return self._summary[cid]
        path = self._path(cid)
        if path is not None and path.is_file() and path.with_suffix(".json").is_file():
            try:
                d = json.loads(path.with_suffix(".json").read_text())
                s = TrackSummary(int(d["rows"]), tuple(d["start_body"]), tuple(d["end_body"]), float(d["top"]))
                self._summary[cid] = s
                return s
            except (OSError, ValueError, KeyError, TypeError):
                pass
        self[cid]  # builds (or loads) it, records its summary and keeps it at hand for the mission
        return self._summary[cid]

    def warm(self, chunks: list[int] | None = None) -> None:
        """Have every chunk's summary (building the missing tracks one at a time, never holding two)."""
        for cid in (chunks if chunks is not None else list(self)):
            self.summary(cid)

    def _path(self, cid: int) -> Path | None:
        return None if self.folder is None else self.folder / f"track-{self.keys[cid]}.npy"


def _touch(path: Path) -> None:
    try:
        path.touch()
    except OSError:
        pass


def _write_npy(path: Path, rows: np.ndarray) -> None:
    """Write ``rows`` to ``path`` atomically; an unwritable cache only costs time."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
        with tmp.open("wb") as fh:
            np.save(fh, rows, allow_pickle=False)
        tmp.replace(path)
    except OSError:
        pass


def _write_text(path: Path, text: str) -> None:
    try:
        tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
        tmp.write_text(text)
        tmp.replace(path)
    except OSError:
        pass


def prune(folder: Path, keep_bytes: int = TRACK_CACHE_BYTES) -> None:
    """Delete the least recently used track files beyond ``keep_bytes`` in all."""
    try:
        files = sorted(folder.glob("track-*.npy"), key=lambda f: f.stat().st_mtime, reverse=True)
        total = 0
        for f in files:
            total += f.stat().st_size
            if total > keep_bytes:
                f.unlink(missing_ok=True)
                f.with_suffix(".json").unlink(missing_ok=True)
    except OSError:
        pass


__all__ = ["TRACK_VERSION", "Summaries", "TrackStore", "TrackSummary", "highest_body", "prune", "start_bounds",
           "track_key", "track_rows"]
