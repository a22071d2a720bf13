"""Infill: parallel hatch lines clipped to an area by a vectorised scanline, and their print order.

Lines run at ``angle`` on a grid of spacing ``s`` anchored at the layer frame's origin (so the
lines of successive layers stack); each scanline's crossings with the area's rings are sorted and
paired (even-odd rule), which handles holes and several islands in one pass.
"""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry.base import BaseGeometry

from .walls import polygons

_SMALL = 48  # up to this many segments the nearest-neighbour loop runs in plain Python


def _edges(area: BaseGeometry) -> np.ndarray:
    """Every ring edge of the area as (m, 2, 2) start/end points."""
    parts = []
    for poly in polygons(area):
        for ring in (poly.exterior, *poly.interiors):
            xy = np.asarray(ring.coords)[:, :2]
            parts.append(np.stack([xy[:-1], xy[1:]], axis=1))
    return np.concatenate(parts) if parts else np.zeros((0, 2, 2))


def hatch(area: BaseGeometry, spacing: float, angle: float) -> np.ndarray:
    """Segments (m, 2, 2) of the lines at ``angle`` (rad), ``spacing`` apart, inside ``area``."""
    if not spacing > 0:
        raise ValueError(f"hatch spacing must be > 0, got {spacing!r}")
    edges = _edges(area)
    if len(edges) == 0:
        return np.zeros((0, 2, 2))
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, s], [-s, c]])  # world -> hatch frame: lines along the hatch x axis
    e = edges @ rot.T
    y0, y1 = e[:, 0, 1], e[:, 1, 1]
    lo, hi = np.minimum(y0, y1), np.maximum(y0, y1)
    # scanline k sits at y = (k + 1/2) s; an edge takes the lines with lo <= y < hi (half-open)
    k_lo = np.ceil(lo / spacing - 0.5).astype(np.int64)
    k_hi = np.ceil(hi / spacing - 0.5).astype(np.int64)
    count = np.maximum(k_hi - k_lo, 0)
    if count.sum() == 0:
        return np.zeros((0, 2, 2))
    idx = np.repeat(np.arange(len(e)), count)
    k = np.repeat(k_lo, count) + (np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count))
    y = (k + 0.5) * spacing
    ey0, ey1 = y0[idx], y1[idx]
    x0, x1 = e[idx, 0, 0], e[idx, 1, 0]
    x = x0 + (y - ey0) * (x1 - x0) / (ey1 - ey0)
    order = np.lexsort((x, k))
    k, x, y = k[order], x[order], y[order]
    # crossings come in pairs per scanline (closed rings); pair them up in order
    if len(k) % 2:
        raise ValueError("hatch: odd number of scanline crossings (the area's rings are not closed)")
    ka, kb = k[0::2], k[1::2]
    if np.any(ka != kb):
        raise ValueError("hatch: unpaired scanline crossing (the area's rings are not closed)")
    xa, xb, yl = x[0::2], x[1::2], y[0::2]
    keep = xb - xa > 1e-12
    seg = np.stack([np.stack([xa, yl], axis=1), np.stack([xb, yl], axis=1)], axis=1)[keep]
    return seg @ rot  # hatch frame -> world


def order_segments(seg: np.ndarray, start: np.ndarray, first: int | None = None) -> np.ndarray:
    """Greedy nearest-neighbour order of segments from ``start``, each flipped to begin at its nearer end.

    ``first`` forces the segment to begin with (it still starts at its end nearer ``start``).
    """
    n = len(seg)
    if n == 0:
        return seg
    seg = np.asarray(seg, dtype=float)
    if n <= _SMALL:
        return _order_small(seg, start, first)
    ends = seg.reshape(2 * n, 2).copy()  # row 2i: segment i's start, row 2i + 1: its end
    dist = np.empty(2 * n)
    out = np.empty_like(seg)
    pos = np.asarray(start, dtype=float)
    for i in range(n):
        np.einsum("ij,ij->i", ends - pos, ends - pos, out=dist)
        if i == 0 and first is not None:
            j = 2 * first + int(dist[2 * first + 1] < dist[2 * first])
        else:
            j = int(np.argmin(dist))
        s, flip = divmod(j, 2)
        out[i] = seg[s, ::-1] if flip else seg[s]
        ends[2 * s:2 * s + 2] = np.inf
        pos = out[i, 1]
    return out


def _order_small(seg: np.ndarray, start: np.ndarray, first: int | None) -> np.ndarray:
    """:func:`order_segments` in plain Python: faster than array calls for a few dozen segments."""
    n = len(seg)
    pts = seg.reshape(2 * n, 2).tolist()
    used = [False] * n
    px, py = float(start[0]), float(start[1])
    picks = []
    for i in range(n):
        candidates = (2 * first, 2 * first + 1) if (i == 0 and first is not None) else range(2 * n)
        best, bj = math.inf, -1
        for j in candidates:
            if used[j >> 1]:
                continue
            x, y = pts[j]
            d = (x - px) * (x - px) + (y - py) * (y - py)
            if d < best:
                best, bj = d, j
        used[bj >> 1] = True
        picks.append(bj)
        px, py = pts[bj ^ 1]
    idx = np.array(picks)
    out = seg[idx >> 1]
    flip = (idx & 1).astype(bool)
    out[flip] = out[flip][:, ::-1]
    return out


def travel_length(seg: np.ndarray, start: np.ndarray) -> float:
    """Total travel of visiting ordered segments from ``start``."""
    if len(seg) == 0:
        return 0.0
    hops = np.linalg.norm(seg[1:, 0] - seg[:-1, 1], axis=1).sum()
    return float(hops + np.linalg.norm(seg[0, 0] - np.asarray(start)))


def order_infill(seg: np.ndarray, start: np.ndarray) -> np.ndarray:
    """The best of three greedy orders: from the segment nearest ``start``, or from either end of the area.

    Greedy nearest neighbour begun in the middle of a long band leaves a far remainder; begun at
    an end of the band's main axis it sweeps it once.
    """
    if len(seg) < 3:
        return order_segments(seg, start)
    best = order_segments(seg, start)
    hops = np.linalg.norm(best[1:, 0] - best[:-1, 1], axis=1)
    if hops.max() <= 3 * np.median(hops):  # no jump back: the greedy order swept the area once
        return best
    mid = seg.mean(axis=1)
    centred = mid - mid.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    proj = centred @ axis
    cost = travel_length(best, start)
    for first in (int(np.argmin(proj)), int(np.argmax(proj))):
        cand = order_segments(seg, start, first=first)
        c = travel_length(cand, start)
        if c < cost:
            best, cost = cand, c
    return best


def infill_lines(area: BaseGeometry, bead_width: float, density: float, pattern: str,
                 angle: float, layer: int) -> np.ndarray:
    """The unordered infill segments of one layer: ``lines`` turn 90 deg every layer, ``grid`` crosses both."""
    if density <= 0 or area.is_empty:
        return np.zeros((0, 2, 2))
    if pattern == "lines":
        return hatch(area, bead_width / density, angle + (math.pi / 2) * (layer % 2))
    if pattern == "grid":
        spacing = 2 * bead_width / density
        return np.concatenate([hatch(area, spacing, angle), hatch(area, spacing, angle + math.pi / 2)])
    raise ValueError(f"unknown infill pattern {pattern!r} (expected 'lines' or 'grid')")
