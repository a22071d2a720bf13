"""Print quality against the plan: bead deviation from the G-code, coverage, precision, material.

The plan of a chunk is the set of extrusion segments of its toolpath. A bead's deviation is its
exact distance to the nearest of those segments, found with a k-d tree over samples of the
segments and an exact point-segment distance on the candidates the tree returns.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..slicing.toolpath import Toolpath


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points p to segments ab, all (M, 3), row by row."""
    ab = b - a
    denom = np.einsum("ij,ij->i", ab, ab)
    t = np.einsum("ij,ij->i", p - a, ab) / np.where(denom > 0, denom, 1.0)
    t = np.clip(np.where(denom > 0, t, 0.0), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


class PathDistance:
    """Distances of points to the extrusion segments of one toolpath, and the coverage of those segments."""

    def __init__(self, toolpath: Toolpath, bead_width: float) -> None:
        if not bead_width > 0:
            raise ValueError(f"bead width must be > 0, got {bead_width!r}")
        ext = toolpath.select(toolpath.extruding)
        if len(ext) == 0:
            raise ValueError("the toolpath has no extrusion segment to measure against")
        self.bead_width = float(bead_width)
        self.a = ext.start
        self.b = ext.end
        self.length = ext.length
        self.planned_length = float(self.length.sum())
        self.planned_volume = float(ext.volume.sum())
        # samples every h along each segment: the nearest point of any segment lies within h/2 of one
        self.h = self.bead_width / 4.0
        pieces = np.maximum(np.ceil(self.length / self.h).astype(np.int64), 1)
        seg = np.repeat(np.arange(len(ext)), pieces)
        offsets = np.cumsum(pieces) - pieces
        local = np.arange(len(seg)) - np.repeat(offsets, pieces)
        # sample at the middle of each piece: spacing along the segment at most h
        t = (local + 0.5) / pieces[seg]
        self.sample_seg = seg
        self.sample_weight = self.length[seg] / pieces[seg]
        self.samples = self.a[seg] + t[:, None] * (self.b[seg] - self.a[seg])
        self._sample_tree = cKDTree(self.samples)
        ends = np.concatenate([self.a, self.b])
        self._tree = cKDTree(np.concatenate([self.samples, ends]))
        self._point_seg = np.concatenate([seg, np.arange(len(ext)), np.arange(len(ext))])

    def distance(self, points: np.ndarray, exact_within: float | None = None) -> np.ndarray:
        """Distance of each point (M, 3) to the nearest extrusion segment, m.

        Exact for points within ``exact_within`` (default 20 bead widths) of the path; farther
        points get the distance to the nearest sample, which errs by at most a quarter bead width.
        """
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(points) == 0:
            return np.zeros(0)
        exact_within = 20.0 * self.bead_width if exact_within is None else exact_within
        d_nn, _ = self._tree.query(points)
        out = d_nn.copy()
        near = np.flatnonzero(d_nn <= exact_within)
        if len(near):
            # every segment has a sample within h/2 of its nearest point, so radius d_nn + h/2 finds it
            balls = self._tree.query_ball_point(points[near], d_nn[near] + 0.5 * self.h + 1e-12)
            sizes = np.fromiter((len(b) for b in balls), dtype=np.int64, count=len(balls))
            cand = self._point_seg[np.concatenate(balls).astype(np.int64)]
            owner = np.repeat(np.arange(len(near)), sizes)
            d = point_segment_distance(points[near][owner], self.a[cand], self.b[cand])
            starts = np.cumsum(sizes) - sizes
            out[near] = np.minimum.reduceat(d, starts)
        return out

    def samples_near(self, points: np.ndarray, radius: float | None = None) -> np.ndarray:
        """Indices of the path samples within ``radius`` (default half a bead width) of any point."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(points) == 0:
            return np.zeros(0, dtype=np.int64)
        radius = 0.5 * self.bead_width if radius is None else radius
        hits = self._sample_tree.query_ball_point(points, radius * (1 + 1e-9))
        return np.unique(np.concatenate([np.asarray(h, dtype=np.int64) for h in hits]))

    def covered_length(self, beads: np.ndarray, radius: float | None = None) -> float:
        """Planned extrusion length with a bead centre within ``radius`` (default half a bead width), m."""
        beads = np.asarray(beads, dtype=float).reshape(-1, 3)
        if len(beads) == 0:
            return 0.0
        radius = 0.5 * self.bead_width if radius is None else radius
        d, _ = cKDTree(beads).query(self.samples, distance_upper_bound=radius * (1 + 1e-9))
        return float(self.sample_weight[np.isfinite(d)].sum())


@dataclass(frozen=True)
class PrintMetrics:
    """Quality of one chunk or of the whole print (SI inside; mm and litres where the name says)."""

    beads: int
    rms_mm: float
    max_mm: float
    mean_normalised: float
    precision: float
    coverage: float
    material_used_l: float
    material_planned_l: float
    material_ratio: float
    print_time_s: float

    def to_json(self) -> dict:
        return {k: (float(v) if isinstance(v, float) else v) for k, v in asdict(self).items()}


def summarise(distances: np.ndarray, volumes: np.ndarray, times: np.ndarray, covered_m: float,
              planned_m: float, planned_volume: float, bead_width: float) -> PrintMetrics:
    """Metrics from bead distances (m), bead volumes (m^3), bead times and the covered length."""
    n = len(distances)
    used = float(np.sum(volumes))
    return PrintMetrics(
        beads=int(n),
        rms_mm=float(np.sqrt(np.mean(distances**2)) * 1e3) if n else 0.0,
        max_mm=float(np.max(distances) * 1e3) if n else 0.0,
        mean_normalised=float(np.mean(distances) / bead_width) if n else 0.0,
        precision=float(np.mean(distances <= 0.5 * bead_width)) if n else 0.0,
        coverage=float(covered_m / planned_m) if planned_m > 0 else 0.0,
        material_used_l=used * 1e3,
        material_planned_l=planned_volume * 1e3,
        material_ratio=used / planned_volume if planned_volume > 0 else 0.0,
        print_time_s=float(np.max(times) - np.min(times)) if n else 0.0,
    )


def print_metrics(
    paths: dict[int, PathDistance],
    centre: np.ndarray,
    volume: np.ndarray,
    time: np.ndarray,
    chunk: np.ndarray,
    bead_width: float,
) -> tuple[dict[int, PrintMetrics], PrintMetrics]:
    """Per-chunk and whole-print metrics of the beads against each chunk's planned extrusion.

    Beads with a chunk id not in ``paths`` are measured against no plan and counted only as material.
    """
    centre = np.asarray(centre, dtype=float).reshape(-1, 3)
    chunk = np.asarray(chunk)
    per: dict[int, PrintMetrics] = {}
    all_d, all_v, all_t = [], [], []
    covered = planned = planned_vol = 0.0
    for cid, path in paths.items():
        mask = chunk == cid
        d = path.distance(centre[mask])
        cov = path.covered_length(centre[mask])
        per[cid] = summarise(d, volume[mask], time[mask], cov, path.planned_length,
                             path.planned_volume, bead_width)
        all_d.append(d)
        all_v.append(volume[mask])
        all_t.append(time[mask])
        covered += cov
        planned += path.planned_length
        planned_vol += path.planned_volume
    d_all = np.concatenate(all_d) if all_d else np.zeros(0)
    v_all = np.asarray(volume, dtype=float)
    t_all = np.concatenate(all_t) if all_t else np.zeros(0)
    total = summarise(d_all, v_all, t_all if len(t_all) else np.asarray(time), covered, planned,
                      planned_vol, bead_width)
    return per, total
