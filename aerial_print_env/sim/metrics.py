"""Print quality against the plan: deviation by correspondence, shape, material distribution, support.

The plan of a chunk is its *extrusion path*: its extruding moves end to end, each point named by
its arc length s along that path (:func:`aerial_print_env.sim.references.extrusion_arc`). Every
bead knows where the reference was on that path when its material left the nozzle (``ref``), so
its **deviation** is its distance to the move of the path at that s: a bead one layer too high
scores a layer height, a bead on the neighbouring line their spacing. The **shape** distance is
the distance to the nearest extruding move of the whole chunk (what a scan of the finished part
would show; a bead on the wrong line scores nearly 0 there). Every figure is weighted by the
beads' material volume. The **material distribution** compares, per fixed length of path (2 bead
widths), the material deposited there (each bead at the path point nearest to it, spread over
its own length) with the material planned there; its relative L1 difference is the extrusion
error, so lingering, racing ahead and stalling all show. Exact point-segment distances, found
with a k-d tree over samples of the moves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

from ..slicing.toolpath import Toolpath
from .references import extrusion_arc

BIN_WIDTHS = 2.0  # length of a material-distribution bin along the path, in bead widths
DEFAULT_WITHIN_MM = (1.0, 2.5)
DEFAULT_COVERAGE_MM = 2.5


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points p to segments ab, all (M, 3), row by row."""
    return point_segment(p, a, b)[0]


def point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from points p to segments ab (all (M, 3), row by row) and the parameter t in [0, 1]
    of the closest point."""
    ab = b - a
    denom = np.einsum("ij,ij->i", ab, ab)
    t = np.einsum("ij,ij->i", p - a, ab) / np.where(denom > 0, denom, 1.0)
    t = np.clip(np.where(denom > 0, t, 0.0), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1), t


@njit("void(float64[:, :], float64[:, :], float64[:], float64[:], float64[:, :], float64[:], float64, float64[:])",
      cache=True, nogil=True)
def corresponding_distance(a, b, arc_start, length, points, s, slack, out):  # noqa: ANN001, ANN201
    """Distance of each point to the move (a, b) of the path at arc length ``s`` (the last move
    that starts at or before s; the first for an s before the path), or to a neighbouring move
    that reaches within ``slack`` of s, whichever is less, into ``out``. ``arc_start`` is sorted."""
    m = a.shape[0]
    for i in range(points.shape[0]):
        si = s[i]
        lo, hi = 0, m  # binary search: the last move starting at or before si
        while lo < hi:
            mid = (lo + hi) // 2
            if arc_start[mid] <= si:
                lo = mid + 1
            else:
                hi = mid
        idx = min(max(lo - 1, 0), m - 1)
        best = np.inf
        for j in range(max(idx - 1, 0), min(idx + 2, m)):
            if j != idx and not (arc_start[j] <= si + slack and arc_start[j] + length[j] >= si - slack):
                continue
            t, den = 0.0, 0.0
            for k in range(3):
                den += (b[j, k] - a[j, k]) ** 2
                t += (points[i, k] - a[j, k]) * (b[j, k] - a[j, k])
            t = min(max(t / den, 0.0), 1.0) if den > 0 else 0.0
            d2 = 0.0
            for k in range(3):
                e = points[i, k] - (a[j, k] + t * (b[j, k] - a[j, k]))
                d2 += e * e
            best = min(best, math.sqrt(d2))
        out[i] = best


def within_key(mm: float) -> str:
    """The metric key of a tolerance: 1.0 -> ``within_1mm``, 2.5 -> ``within_2p5mm``."""
    return "within_" + f"{mm:g}".replace(".", "p") + "mm"


class PathDistance:
    """The extrusion path of one chunk's toolpath: distances of points to it (nearest move, or the
    move at a given arc length), where along it they lie, and the material it plans.

    ``moves`` (a mask or indices over the toolpath's moves) restricts the plan to a stretch of the
    G-code (an episode that printed only part of a chunk), and ``arc`` (s0, s1) the planned material
    to the stretch of path between those arc lengths (where the reference started and stopped);
    arc lengths stay those of the whole chunk, so that the beads' reference positions keep their
    meaning.
    """

    def __init__(self, toolpath: Toolpath, bead_width: float, moves: np.ndarray | None = None,
                 arc: tuple[float, float] | None = None) -> None:
        if not bead_width > 0:
            raise ValueError(f"bead width must be > 0, got {bead_width!r}")
        keep = toolpath.extruding.copy()
        if moves is not None:
            sel = np.zeros(len(toolpath), bool)
            sel[np.asarray(moves)] = True
            keep &= sel
        ext = toolpath.select(keep)
        if len(ext) == 0:
            raise ValueError("the toolpath has no extrusion segment to measure against")
        self.bead_width = float(bead_width)
        self.a = np.ascontiguousarray(ext.start, dtype=np.float64)
        self.b = np.ascontiguousarray(ext.end, dtype=np.float64)
        self.length = np.ascontiguousarray(ext.length, dtype=np.float64)
        self.volume = ext.volume
        # arc length of the chunk's path at each move's start
        self.arc_start = np.ascontiguousarray(extrusion_arc(toolpath)[keep], dtype=np.float64)
        self.arc = None if arc is None else (float(arc[0]), float(arc[1]))
        self._bins: tuple[np.ndarray, np.ndarray] | None = None  # bins(), built once
        self.planned_length = float(self.length.sum())
        self.planned_volume = float(ext.volume.sum())
        if self.arc is not None:
            if not self.arc[1] > self.arc[0]:
                raise ValueError(f"the planned stretch of path must have a positive length, got arc {arc!r}")
            _, planned = self.bins()
            self.planned_volume = float(planned.sum())
            self.planned_length = float(min(self.arc[1], self.arc_start[-1] + self.length[-1])
                                        - max(self.arc[0], self.arc_start[0]))
        # samples every h along each segment: the nearest point of any segment lies within h/2 of one
        self.h = self.bead_width / 4.0
        pieces = np.maximum(np.ceil(self.length / self.h).astype(np.int64), 1)
        seg = np.repeat(np.arange(len(ext)), pieces)
        offsets = np.cumsum(pieces) - pieces
        local = np.arange(len(seg)) - np.repeat(offsets, pieces)
        # sample at the middle of each piece: spacing along the segment at most h
        t = (local + 0.5) / pieces[seg]
        self._sample_t = t
        self.samples = self.a[seg] + t[:, None] * (self.b[seg] - self.a[seg])
        ends = np.concatenate([self.a, self.b])
        self._tree = cKDTree(np.concatenate([self.samples, ends]))
        self._point_seg = np.concatenate([seg, np.arange(len(ext)), np.arange(len(ext))])

    def distance(self, points: np.ndarray, exact_within: float | None = None) -> np.ndarray:
        """Distance of each point (M, 3) to the nearest extrusion segment, m (the *shape* distance).

        Exact for points within ``exact_within`` (default 20 bead widths) of the path; farther
        points get the distance to the nearest sample, which errs by at most a quarter bead width.
        """
        return self.nearest(points, exact_within)[0]

    def nearest(self, points: np.ndarray, exact_within: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Distance of each point (M, 3) to the nearest extrusion segment, m, and the arc length of
        the chunk's path at that nearest point, m (see :meth:`distance` for the accuracy)."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(points) == 0:
            return np.zeros(0), np.zeros(0)
        exact_within = 20.0 * self.bead_width if exact_within is None else exact_within
        d_nn, i_nn = self._tree.query(points)
        out = d_nn.copy()
        seg = self._point_seg[i_nn]
        t = np.where(i_nn < len(self.samples), self._sample_t[np.minimum(i_nn, len(self.samples) - 1)],
                     np.where(i_nn < len(self.samples) + len(self.a), 0.0, 1.0))
        near = np.flatnonzero(d_nn <= exact_within)
        if len(near):
            # every segment has a sample within h/2 of its nearest point, so radius d_nn + h/2 finds it
            balls = self._tree.query_ball_point(points[near], d_nn[near] + 0.5 * self.h + 1e-12)
            sizes = np.fromiter((len(b) for b in balls), dtype=np.int64, count=len(balls))
            cand = self._point_seg[np.concatenate(balls).astype(np.int64)]
            owner = np.repeat(np.arange(len(near)), sizes)
            d, tt = point_segment(points[near][owner], self.a[cand], self.b[cand])
            order = np.lexsort((d, owner))  # by owner, the closest first
            first = order[np.cumsum(sizes) - sizes]
            out[near], seg[near], t[near] = d[first], cand[first], tt[first]
        return out, self.arc_start[seg] + t * self.length[seg]

    def corresponding(self, points: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Distance of each point (M, 3) to the move of the path at arc length ``s`` (M,), m: the
        planned extrusion the point was meant to be. Moves that reach within a quarter bead width
        of s count too (the reference's position is known to a tick); an s outside this plan's
        stretch takes its nearest move, and a NaN s (correspondence unknown) the shape distance."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        s = np.asarray(s, dtype=float).reshape(-1)
        if len(points) == 0:
            return np.zeros(0)
        out = np.empty(len(points))
        known = np.isfinite(s)
        if known.all():  # the usual case (beads laid in the simulator): one compiled call
            corresponding_distance(self.a, self.b, self.arc_start, self.length, np.ascontiguousarray(points),
                                   np.ascontiguousarray(s), 0.25 * self.bead_width, out)
            return out
        if (~known).any():
            out[~known] = self.distance(points[~known])
        if known.any():
            p = np.ascontiguousarray(points[known])
            d = np.empty(len(p))
            corresponding_distance(self.a, self.b, self.arc_start, self.length, p,
                                   np.ascontiguousarray(s[known]), 0.25 * self.bead_width, d)
            out[known] = d
        return out

    # -- material along the path -------------------------------------------------------------
    def bins(self) -> tuple[np.ndarray, np.ndarray]:
        """Edges (B+1,) of the material-distribution bins along the chunk's arc length, m, and the
        material planned in each (B,), m^3 (exact: the plan's volume density is piecewise constant);
        built once (read-only)."""
        if self._bins is None:
            self._bins = self._built_bins()
            for a in self._bins:
                a.flags.writeable = False
        return self._bins

    def _built_bins(self) -> tuple[np.ndarray, np.ndarray]:
        lo = float(self.arc_start.min())
        hi = float((self.arc_start + self.length).max())
        if self.arc is not None:
            lo, hi = max(lo, self.arc[0]), max(min(hi, self.arc[1]), max(lo, self.arc[0]) + 1e-9)
        length = BIN_WIDTHS * self.bead_width
        n = max(int(np.ceil((hi - lo) / length - 1e-9)), 1)
        edges = lo + length * np.arange(n + 1)
        # cumulative planned volume at the moves' ends: the extruding moves tile their stretch of arc
        order = np.argsort(self.arc_start)
        knots = np.concatenate([self.arc_start[order[:1]], self.arc_start[order] + self.length[order]])
        cum = np.concatenate([[0.0], np.cumsum(self.volume[order])])
        planned = np.diff(np.interp(edges, knots, cum))
        return edges, planned

    def deposited(self, edges: np.ndarray, s: np.ndarray, volume: np.ndarray, spread: float) -> np.ndarray:
        """Material per bin (B,) of beads at arc lengths ``s`` with ``volume``, each spread evenly over
        ``spread`` m of path around its s (so that a steady line of beads fills the bins evenly)."""
        s = np.asarray(s, float)
        volume = np.asarray(volume, float)
        out = np.zeros(len(edges) - 1)
        if not len(s):
            return out
        nb = len(edges) - 1
        width = float(edges[1] - edges[0]) if nb else 1.0
        half = 0.5 * min(max(spread, 1e-12), width)  # a bead then reaches into two bins at most
        a, b = s - half, s + half
        k0 = np.clip(np.floor((a - edges[0]) / width).astype(np.int64), 0, nb - 1)
        k1 = np.clip(np.floor((b - edges[0]) / width).astype(np.int64), 0, nb - 1)
        split = np.where(k1 > k0, np.clip((edges[np.minimum(k0 + 1, nb)] - a) / (b - a), 0.0, 1.0), 1.0)
        # material before the first edge or past the last stays in the end bins (the clipped indices)
        out = np.bincount(k0, weights=volume * split, minlength=nb) + np.bincount(k1, weights=volume * (1.0 - split),
                                                                                 minlength=nb)
        return out


@dataclass(frozen=True)
class ChunkQuality:
    """What one chunk's beads say about its print, before reduction (per bead and per bin)."""

    deviation: np.ndarray  # by correspondence (M,), m
    shape: np.ndarray  # to the nearest planned move (M,), m
    volume: np.ndarray  # (M,), m^3
    time: np.ndarray  # (M,), s
    unsupported: np.ndarray  # (M,) bool
    planned_bins: np.ndarray  # (B,), m^3
    deposited_bins: np.ndarray  # all material placed on the path (B,), m^3
    covering_bins: np.ndarray  # material within the coverage tolerance of its own move (B,), m^3
    off_path: float  # material farther than a bead width from every planned move, m^3
    planned_length: float
    planned_volume: float


def bead_deviations(paths: Mapping[int, PathDistance], centre: np.ndarray, chunk: np.ndarray,
                    ref: np.ndarray) -> np.ndarray:
    """Each bead's correspondence deviation (M,), m: its distance to the move of its chunk's path at
    its reference arc length ``ref`` (:meth:`PathDistance.corresponding`); NaN where its chunk has no path."""
    out = np.full(len(chunk), np.nan)
    for cid in set(np.asarray(chunk).tolist()):
        path = paths.get(cid)
        if path is not None:
            sel = chunk == cid
            out[sel] = path.corresponding(centre[sel], ref[sel])
    return out


@njit("void(float64[:, :], float64[:, :], float64[:], float64[:], int64[:], int64[:], float64[:], int64[:],"
      " float64[:, :], float64[:], float64[:])", cache=True, nogil=True)
def grouped_corresponding(a, b, arc_start, length, first, count, slack, group, points, s, out):  # noqa: ANN001, ANN201
    """:func:`corresponding_distance` of each point against its own path: paths laid end to end
    (path g: moves ``first[g]`` to ``first[g] + count[g]``, slack ``slack[g]``), point i's path
    ``group[i]`` (the caller gives every point a path and a finite ``s``), into ``out``."""
    for i in range(points.shape[0]):
        g = group[i]
        o, e = first[g], first[g] + count[g]
        corresponding_distance(a[o:e], b[o:e], arc_start[o:e], length[o:e], points[i:i + 1], s[i:i + 1], slack[g],
                               out[i:i + 1])


class PathSet:
    """The extrusion paths of many chunks (id -> :class:`PathDistance`) laid end to end, so that
    :meth:`deviations` scores the beads of every chunk in one compiled call (the reward does it at
    every step that lays beads)."""

    def __init__(self, paths: Mapping[int, PathDistance]) -> None:
        self.paths = dict(paths)
        ids = list(self.paths)
        self._group = {cid: g for g, cid in enumerate(ids)}
        parts = [self.paths[c] for c in ids]
        self.count = np.array([len(p.a) for p in parts], dtype=np.int64)
        self.first = np.concatenate([[0], np.cumsum(self.count)[:-1]]).astype(np.int64)
        self.slack = np.array([0.25 * p.bead_width for p in parts], dtype=np.float64)

        def stack(name: str, shape: tuple[int, ...]) -> np.ndarray:
            return np.ascontiguousarray(np.concatenate([getattr(p, name) for p in parts]) if parts else np.zeros(shape),
                                        dtype=np.float64)

        self.a, self.b = stack("a", (0, 3)), stack("b", (0, 3))
        self.arc_start, self.length = stack("arc_start", (0,)), stack("length", (0,))

    def deviations(self, centre: np.ndarray, chunk: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """:func:`bead_deviations` of these paths, the same numbers: one compiled call for the beads
        with a known reference on a chunk with a path (and at least one move), the others as it does."""
        centre = np.ascontiguousarray(centre, dtype=np.float64).reshape(-1, 3)
        ref = np.ascontiguousarray(ref, dtype=np.float64).reshape(-1)
        chunk = np.asarray(chunk).tolist()
        group = np.array([self._group.get(c, -1) for c in chunk], dtype=np.int64)
        fast = (group >= 0) & np.isfinite(ref)
        if len(group):
            fast &= self.count[np.maximum(group, 0)] > 0
        out = np.full(len(group), np.nan)
        if fast.all():
            grouped_corresponding(self.a, self.b, self.arc_start, self.length, self.first, self.count, self.slack,
                                  group, centre, ref, out)
            return out
        if fast.any():
            d = np.empty(int(fast.sum()))
            grouped_corresponding(self.a, self.b, self.arc_start, self.length, self.first, self.count, self.slack,
                                  group[fast], np.ascontiguousarray(centre[fast]), np.ascontiguousarray(ref[fast]), d)
            out[fast] = d
        rest = ~fast
        out[rest] = bead_deviations(self.paths, centre[rest], np.asarray(chunk)[rest], ref[rest])
        return out


def chunk_quality(path: PathDistance, centre: np.ndarray, volume: np.ndarray, time: np.ndarray,
                  ref: np.ndarray | None = None, unsupported: np.ndarray | None = None,
                  spacing: float | None = None, coverage_mm: float = DEFAULT_COVERAGE_MM) -> ChunkQuality:
    """Deviation, shape distance and material distribution of one chunk's beads."""
    centre = np.asarray(centre, float).reshape(-1, 3)
    m = len(centre)
    volume = np.asarray(volume, float).reshape(-1)
    ref = np.full(m, np.nan) if ref is None else np.asarray(ref, float).reshape(-1)
    unsupported = np.zeros(m, bool) if unsupported is None else np.asarray(unsupported, bool).reshape(-1)
    w = path.bead_width
    spacing = 0.5 * w if spacing is None else float(spacing)
    shape, s_near = path.nearest(centre)
    dev = path.corresponding(centre, ref)
    edges, planned = path.bins()
    on = shape <= w
    deposited = path.deposited(edges, s_near[on], volume[on], spacing)
    good = on & (dev <= coverage_mm * 1e-3)
    covering = path.deposited(edges, s_near[good], volume[good], spacing)
    return ChunkQuality(dev, shape, volume, np.asarray(time, float).reshape(-1), unsupported, planned, deposited,
                        covering, float(volume[~on].sum()), path.planned_length, path.planned_volume)


def weighted_quantile(x: np.ndarray, w: np.ndarray, q: float) -> float:
    """The q-quantile of values x with weights w (the smallest x whose cumulative weight reaches q)."""
    if len(x) == 0 or not np.sum(w) > 0:
        return 0.0
    order = np.argsort(x)
    cum = np.cumsum(w[order])
    return float(x[order][min(np.searchsorted(cum, q * cum[-1] * (1 - 1e-12)), len(x) - 1)])


@dataclass(frozen=True)
class PrintMetrics:
    """Quality of one chunk or of the whole print (SI inside; mm and litres where the name says).

    Deviation figures are by correspondence and weighted by material volume; ``shape_rms_mm`` is
    the distance to the nearest planned move; ``within`` maps ``within_<x>mm`` keys to the share
    of material within x mm of its planned move; ``coverage`` is the share of the planned
    material matched, along the path, by material within ``coverage_mm`` of its own move;
    ``extrusion_error`` the relative L1 difference of deposited and planned material along the
    path (material off the path counted whole); ``unsupported`` the share of material that fell.
    """

    beads: int
    rms_mm: float
    shape_rms_mm: float
    p50_mm: float
    p95_mm: float
    max_mm: float
    mean_normalised: float
    precision: float
    coverage: float
    extrusion_error: float
    unsupported: float
    material_used_l: float
    material_planned_l: float
    material_ratio: float
    print_time_s: float
    within: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        out = {k: (float(v) if isinstance(v, float) else v) for k, v in self.__dict__.items() if k != "within"}
        out.update({k: float(v) for k, v in self.within.items()})
        return out


def summarise(parts: list[ChunkQuality], bead_width: float, within_mm: tuple[float, ...] = DEFAULT_WITHIN_MM,
              ) -> PrintMetrics:
    """One :class:`PrintMetrics` over the beads and bins of ``parts`` (one chunk, or all of them)."""
    def cat(name: str) -> np.ndarray:
        return np.concatenate([getattr(p, name) for p in parts]) if parts else np.zeros(0)

    dev, shape, vol, times = cat("deviation"), cat("shape"), cat("volume"), cat("time")
    unsup = cat("unsupported").astype(bool)
    planned, deposited, covering = cat("planned_bins"), cat("deposited_bins"), cat("covering_bins")
    off = float(sum(p.off_path for p in parts))
    planned_volume = float(sum(p.planned_volume for p in parts))
    n = len(dev)
    used = float(vol.sum())
    wsum = used if used > 0 else 0.0

    def share(mask: np.ndarray) -> float:
        return float(vol[mask].sum() / wsum) if wsum > 0 else 0.0

    def wmean(x: np.ndarray) -> float:
        return float(np.dot(vol, x) / wsum) if wsum > 0 else (float(np.mean(x)) if n else 0.0)

    plan_total = float(planned.sum())
    return PrintMetrics(
        beads=int(n),
        rms_mm=float(np.sqrt(wmean(dev**2)) * 1e3) if n else 0.0,
        shape_rms_mm=float(np.sqrt(wmean(shape**2)) * 1e3) if n else 0.0,
        p50_mm=weighted_quantile(dev, vol, 0.5) * 1e3,
        p95_mm=weighted_quantile(dev, vol, 0.95) * 1e3,
        max_mm=float(np.max(dev[vol > 0]) * 1e3) if (vol > 0).any() else 0.0,
        mean_normalised=wmean(dev) / bead_width if n else 0.0,
        precision=share(dev <= 0.5 * bead_width),
        coverage=float(np.minimum(covering, planned).sum() / plan_total) if plan_total > 0 else 0.0,
        extrusion_error=float((np.abs(deposited - planned).sum() + off) / plan_total) if plan_total > 0 else 0.0,
        unsupported=share(unsup),
        material_used_l=used * 1e3,
        material_planned_l=planned_volume * 1e3,
        material_ratio=used / planned_volume if planned_volume > 0 else 0.0,
        print_time_s=float(np.max(times) - np.min(times)) if n else 0.0,
        within={within_key(mm): share(dev <= mm * 1e-3) for mm in within_mm},
    )


def print_metrics(
    paths: dict[int, PathDistance],
    centre: np.ndarray,
    volume: np.ndarray,
    time: np.ndarray,
    chunk: np.ndarray,
    bead_width: float,
    ref: np.ndarray | None = None,
    unsupported: np.ndarray | None = None,
    spacing: float | None = None,
    within_mm: tuple[float, ...] = DEFAULT_WITHIN_MM,
    coverage_mm: float = DEFAULT_COVERAGE_MM,
) -> tuple[dict[int, PrintMetrics], PrintMetrics]:
    """Per-chunk and whole-print metrics of the beads against each chunk's planned extrusion.

    ``ref``: each bead's reference position along its chunk's path (NaN or None: unknown, measured
    by shape); ``unsupported``: the beads that fell; ``spacing``: the bead spacing, m (default half
    a bead width). Beads with a chunk id not in ``paths`` count only as material.
    """
    centre = np.asarray(centre, dtype=float).reshape(-1, 3)
    chunk = np.asarray(chunk)
    volume = np.asarray(volume, dtype=float).reshape(-1)
    time = np.asarray(time, dtype=float).reshape(-1)
    ref = np.full(len(centre), np.nan) if ref is None else np.asarray(ref, float).reshape(-1)
    unsupported = np.zeros(len(centre), bool) if unsupported is None else np.asarray(unsupported, bool)
    per: dict[int, PrintMetrics] = {}
    parts = []
    for cid, path in paths.items():
        mask = chunk == cid
        q = chunk_quality(path, centre[mask], volume[mask], time[mask], ref[mask], unsupported[mask], spacing,
                          coverage_mm)
        per[cid] = summarise([q], bead_width, within_mm)
        parts.append(q)
    # one chunk: its own summary is the whole print's (the same beads and bins, in the same order)
    total = next(iter(per.values())) if len(parts) == 1 else summarise(parts, bead_width, within_mm)
    used = float(volume.sum())  # every bead's material, measured against a plan or not
    planned = total.material_planned_l * 1e-3
    total = PrintMetrics(**{**total.__dict__, "within": dict(total.within), "material_used_l": used * 1e3,
                            "material_ratio": used / planned if planned > 0 else 0.0})
    return per, total
