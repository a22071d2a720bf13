"""Exact volume (and cross-section area) below every plane of a family, in one vectorised pass.

For a unit normal n, the field F(x) = 1/2 (x - (n.x) n) has divergence 1 and no flux through a
cap plane n.x = d, so by the divergence theorem the volume of a closed mesh below that plane is

    V(d) = sum over triangles T of  integral over {x in T : n.x <= d} of F . N dA,

and since F is linear, each triangle's term is the (oriented) area of its part below d times F at
that part's centroid: an exact piecewise cubic in d with breaks at the vertex heights. A
triangle entirely below d contributes its whole flux, one straddling d a closed-form partial
term, so all offsets of all normals cost one pass over (triangle, normal) pairs plus the few
(triangle, offset) pairs that straddle. The derivative dV/dd is the cross-section area, the area
of the cut face, and is returned alongside.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Sweep", "volume_below"]


@dataclass(frozen=True, eq=False)
class Sweep:
    """A closed mesh prepared for exact volume-below queries along a fixed set of normals."""

    normals: np.ndarray  # (M, 3) unit normals
    center: np.ndarray  # (3,) origin used for the local heights
    h: np.ndarray  # (3, T, M) vertex heights n.(x - center), ascending over the first axis
    g: np.ndarray  # (3, T, M) flux weights g.x of those vertices (A . F(x), local coordinates)
    whole: np.ndarray  # (T, M) each triangle's whole flux
    volume: float

    @classmethod
    def prepare(cls, vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray) -> "Sweep":
        """Precompute heights and flux weights of every (triangle, normal) pair."""
        v = np.asarray(vertices, dtype=float)
        f = np.asarray(faces, dtype=np.int64)
        n = np.asarray(normals, dtype=float).reshape(-1, 3)
        n = n / np.linalg.norm(n, axis=1, keepdims=True)
        center = 0.5 * (v.min(axis=0) + v.max(axis=0))
        tri = v[f] - center  # (T, 3, 3)
        area = 0.5 * np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # (T, 3)
        # A . F(x) = 1/2 (A . x - (n . A)(n . x)): per vertex from two dot products.
        na = area @ n.T  # (T, M)
        hs, gs = [], []
        for k in range(3):
            hk = tri[:, k] @ n.T  # (T, M)
            ak = np.einsum("tc,tc->t", area, tri[:, k])
            hs.append(hk)
            gs.append(0.5 * (ak[:, None] - na * hk))
        h, g = _sort3(hs, gs)
        whole = (g[0] + g[1] + g[2]) / 3.0
        volume = float(whole[:, 0].sum())
        return cls(n, center, h, g, whole, volume)

    def local_offsets(self, offsets: np.ndarray) -> np.ndarray:
        """World offsets d (n.x = d) of shape (M, D) as heights relative to ``center``."""
        return np.asarray(offsets, dtype=float) - (self.normals @ self.center)[:, None]

    def world_offsets(self, local: np.ndarray) -> np.ndarray:
        return np.asarray(local, dtype=float) + (self.normals @ self.center)[:, None]

    def height_range(self) -> tuple[np.ndarray, np.ndarray]:
        """Lowest and highest local vertex height per normal, shape (M,) each."""
        return self.h[0].min(axis=0), self.h[2].max(axis=0)

    def evaluate(self, offsets: np.ndarray, *, local: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Volume below and cross-section area at each offset; ``offsets`` (M, D) sorted per row."""
        d = np.asarray(offsets, dtype=float)
        if not local:
            d = self.local_offsets(d)
        m_count, n_off = d.shape
        if m_count != self.normals.shape[0]:
            raise ValueError(f"offsets have {m_count} rows but the sweep has {self.normals.shape[0]} normals")
        if n_off == 0:
            return np.zeros_like(d), np.zeros_like(d)
        if np.any(np.diff(d, axis=1) < 0):
            raise ValueError("sweep offsets must be sorted in ascending order along each normal")
        h_lo, h_hi = self.h[0], self.h[2]
        # Per (triangle, normal): offsets [lo, hi) cut the triangle, offsets from hi on lie above it.
        if n_off <= _COUNT_MAX:
            lo = np.zeros(h_lo.shape, dtype=np.int64)
            hi = np.zeros(h_lo.shape, dtype=np.int64)
            for j in range(n_off):
                lo += d[:, j] <= h_lo
                hi += d[:, j] < h_hi
        else:
            span = float(max(np.abs(self.h).max(), np.abs(d).max())) * 4.0 + 1.0
            shift = np.arange(m_count, dtype=float) * span
            flat = (d + shift[:, None]).ravel()
            base = np.arange(m_count) * n_off
            lo = np.searchsorted(flat, h_lo + shift, side="right") - base
            hi = np.searchsorted(flat, h_hi + shift, side="left") - base
        row = np.arange(m_count)
        pos = (row * (n_off + 1) + hi).ravel()
        acc = np.bincount(pos, weights=self.whole.ravel(), minlength=m_count * (n_off + 1))
        volume = np.cumsum(acc.reshape(m_count, n_off + 1), axis=1)[:, :n_off]
        area = np.zeros((m_count, n_off))
        count = np.maximum(hi - lo, 0).ravel()
        total = int(count.sum())
        if total > 0:
            tm = np.repeat(np.arange(count.size), count)
            first = np.repeat(np.cumsum(count) - count, count)
            j = np.repeat(lo.ravel(), count) + (np.arange(total) - first)
            m_idx = tm % m_count
            idx = m_idx * n_off + j
            dv = d.ravel()[idx]
            hh = self.h.reshape(3, -1)[:, tm].T
            gg = self.g.reshape(3, -1)[:, tm].T
            part_v, part_a = _partial(hh, gg, dv)
            size = m_count * n_off
            volume = volume + np.bincount(idx, weights=part_v, minlength=size).reshape(m_count, n_off)
            area = np.bincount(idx, weights=part_a, minlength=size).reshape(m_count, n_off)
        return volume, area


_COUNT_MAX = 24


def _sort3(h: list[np.ndarray], g: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Sort three height arrays elementwise ascending, carrying ``g`` along (a sorting network)."""
    hs = np.stack(h)
    gs = np.stack(g)
    tmp_h = np.empty_like(hs[0])
    tmp_g = np.empty_like(gs[0])
    for a, b in ((0, 1), (1, 2), (0, 1)):
        swap = hs[b] < hs[a]
        for arr, tmp in ((hs, tmp_h), (gs, tmp_g)):
            np.copyto(tmp, arr[a])
            np.copyto(arr[a], arr[b], where=swap)
            np.copyto(arr[b], tmp, where=swap)
    return hs, gs


def _partial(h: np.ndarray, g: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flux and its d-derivative of the part below d of triangles straddling d (sorted heights).

    Below the middle vertex the part is the small triangle at the lowest vertex a (edge fractions
    t on a-b, s on a-c); above it, everything but the small triangle at the highest vertex c
    (fractions u on c-a, w on c-b). Both branches only divide by height differences that are
    positive where the branch applies.
    """
    vol = np.empty(d.shape)
    area = np.empty(d.shape)
    low = d <= h[:, 1]
    for branch in (low, ~low):
        if not branch.any():
            continue
        hb, gb, db = h[branch], g[branch], d[branch]
        if branch is low:
            p, q, r = 0, 1, 2  # apex a, edges to b and c
            sign = 1.0
        else:
            p, q, r = 2, 0, 1  # apex c, edges to a and b
            sign = -1.0
        with np.errstate(divide="ignore", invalid="ignore"):
            i_q = 1.0 / np.abs(hb[:, q] - hb[:, p])
            i_r = 1.0 / np.abs(hb[:, r] - hb[:, p])
        depth = np.abs(db - hb[:, p])
        touch = depth > 0  # a plane through the apex itself cuts off nothing
        x = np.where(touch, np.minimum(depth * np.where(touch, i_q, 0.0), 1.0), 0.0)
        y = np.where(touch, np.minimum(depth * np.where(touch, i_r, 0.0), 1.0), 0.0)
        i_q = np.where(np.isfinite(i_q), i_q, 0.0)
        i_r = np.where(np.isfinite(i_r), i_r, 0.0)
        g_apex = gb[:, p]
        dq, dr = gb[:, q] - g_apex, gb[:, r] - g_apex
        centre = g_apex + (x * dq + y * dr) / 3.0
        xy = x * y
        flux = xy * centre
        rate = (i_q * y + x * i_r) * centre + xy * (i_q * dq + i_r * dr) / 3.0
        if sign > 0:
            vol[branch] = flux
        else:
            vol[branch] = gb.sum(axis=1) / 3.0 - flux
        area[branch] = rate
    return vol, area


def volume_below(vertices: np.ndarray, faces: np.ndarray, normal: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Exact volume of the closed mesh below each plane n.x = d, for one normal and many offsets."""
    offsets = np.asarray(offsets, dtype=float).reshape(-1)
    order = np.argsort(offsets, kind="stable")
    sweep = Sweep.prepare(vertices, faces, np.asarray(normal, dtype=float).reshape(1, 3))
    vol, _ = sweep.evaluate(offsets[order].reshape(1, -1))
    out = np.empty_like(offsets)
    out[order] = vol[0]
    return out
