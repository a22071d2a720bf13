"""The chunker's multi-DoF overhang term: how much of a tree's leaves would print over thin air.

A UAV with a tilting arm prints each chunk along its best build direction (``slicer.mode: auto``,
:mod:`aerial_print_env.geometry.overhang`), so what a cut should avoid is a chunk that overhangs in
*every* direction the slicer may pick, not one that overhangs for horizontal layers only. The term
of a tree with leaves P_1..P_n on a mesh of surface area S is

    weight_overhang * sum_i  min over d in D(P_i) of  U(P_i, d)  /  S,

dimensionless (a share of the mesh's surface), so that a weight of 1 trades one CV point for
one per cent of the surface printed unsupported. Here

* D(P) are the candidates of the slicer's auto mode for the leaf (whatever ``slicer.mode`` is):
  vertical, the leaf's base normal (the normal of the last cut it rests on from above, as
  :func:`aerial_print_env.geometry.chunker.plan_from_search` picks its base, +z on the ground) and
  ``slicer.auto_cone_directions`` x ``slicer.auto_cone_rings`` directions on cones up to the tilt
  limit (``slicer.auto_max_tilt_deg``, else the search's phi_max);
* U(P, d) is the area of the leaf's faces that overhang layers normal to d
  (-n . d > sin(``slicer.overhang_limit_deg``), :func:`overhang.overhang_mask`) and rest on nothing,
  where a face rests when it lies on the ground (z at the mesh's lowest point, facing down) or on
  any cut plane of the leaf's path. Counting every cut face as supported is exact for a chunk's
  base and optimistic for the other cut faces (the plan's analysis supports them only where an
  earlier chunk covers them), and a partial tree's leaves are scored as if they were chunks: a
  cheap, optimistic estimate. It takes the least U, not the slicer's tie-broken choice (which may
  be up to 0.1 % of the chunk's surface worse in overhang to gain staircase quality).

The search ranks candidate cuts before making them, so :meth:`OverhangModel.split` predicts both
sides' U for every candidate plane of a leaf from the leaf's own triangles (the exact area of each
overhanging triangle's part below the plane, a piecewise quadratic in the offset; a face in the
plane rests on it, as after the cut): exact when both
sides stay connected, except that the side below is given the leaf's base normal (it keeps it
unless the cut removes every face it had on that plane); a side that falls apart into pieces
scores at most the prediction (each piece picks its own direction) and gets its true term once
cut. Everything is cached per piece (pieces are shared between trees) and computed with numpy on
the piece's triangles (``to_mesh64``, no trimesh).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import manifold3d
import numpy as np

from .cut import Piece
from .overhang import VERTICAL, cone_directions_of

__all__ = ["OverhangModel", "fraction_below"]

_PLANE_TOL = 1e-6  # m: a vertex this close to a plane lies on it (as in overhang.py)
_FLAT_TOL = 1e-12  # m: a triangle whose heights span less lies in one plane of the family
_PAIRS_PER_BATCH = 2_000_000  # (triangle, candidate) pairs per batch of the split prediction

Bounds = tuple[tuple[tuple[float, float, float], float, int], ...]  # (unit normal, offset, side -1 / +1)


def fraction_below(heights: np.ndarray, offsets: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Share of each triangle's area below each plane: ``heights`` (T, 3) of its vertices along the
    planes' normal, ``offsets`` (C,), ``up`` (T,) whether its normal has a positive component along
    that normal (decides a triangle lying in the plane: below when it faces up, it bounds the solid
    below). Returns (T, C); exact (the area below height t of a triangle is quadratic in t between
    its sorted vertex heights)."""
    h = np.sort(np.asarray(heights, dtype=float), axis=1)
    h0, h1, h2 = h[:, :1], h[:, 1:2], h[:, 2:]
    t = np.asarray(offsets, dtype=float)[None, :]
    span = h2 - h0
    with np.errstate(divide="ignore", invalid="ignore"):
        low = (t - h0) ** 2 / ((h1 - h0) * span)
        high = 1.0 - (h2 - t) ** 2 / ((h2 - h1) * span)
    frac = np.where(t >= h2, 1.0, np.where(t <= h0, 0.0, np.where(t <= h1, low, high)))
    flat = span < _FLAT_TOL
    if flat.any():
        on = np.abs(t - h0) <= _FLAT_TOL
        frac = np.where(flat, np.where(on, np.asarray(up, bool)[:, None], t > h0), frac)
    return np.clip(frac, 0.0, 1.0)


def _dots(vectors: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """(N, 3) x (K, 3) -> (N, K) dot products, without BLAS (tiny inner dimension: BLAS threads only cost here)."""
    return np.einsum("nc,kc->nk", vectors, directions)


@dataclass(frozen=True, eq=False)
class _Geometry:
    """A piece's triangles with what the term needs: vertices (F, 3, 3), unit normals, free area."""

    tri: np.ndarray
    normals: np.ndarray
    free: np.ndarray  # (F,) area of the faces resting on nothing (0 on the ground or a cut plane), m^2
    base: np.ndarray  # (3,) the base normal, into the piece
    value: float  # least unsupported overhang over the candidate directions, m^2


@dataclass(eq=False)
class OverhangModel:
    """Scores trees by their leaves' least unsupported overhang (see the module docstring).

    ``weight`` the term's weight, ``surface`` the mesh's surface area S (m^2), ``ground_z`` the
    ground's height (m), ``limit_rad`` the overhang limit, ``cones`` (K, 3) the cone directions and
    ``cut_normals`` (M, 3) the search's sampled normals (the base normal of a side above a cut).
    """

    weight: float
    surface: float
    ground_z: float
    limit_rad: float
    cones: np.ndarray
    cut_normals: np.ndarray
    _bounds: dict = field(default_factory=dict, repr=False)
    _geometry: dict = field(default_factory=dict, repr=False)
    _splits: dict = field(default_factory=dict, repr=False)

    @classmethod
    def of(cls, solid: manifold3d.Manifold, weight: float, cut_normals: np.ndarray, limit_deg: float,
           max_tilt_rad: float, cone_directions: int, cone_rings: int) -> "OverhangModel":
        """The model of the mesh ``solid`` with the slicer's auto-mode candidates (cones up to ``max_tilt_rad``)."""
        surface = float(solid.surface_area())
        if not (math.isfinite(surface) and surface > 0):
            raise ValueError(f"the overhang term needs a mesh of positive surface area, got {surface!r} m^2")
        cones = np.array([d for _, d in cone_directions_of(max_tilt_rad, cone_directions, cone_rings)]).reshape(-1, 3)
        return cls(float(weight), surface, float(solid.bounding_box()[2]),
                   math.radians(limit_deg), cones, np.asarray(cut_normals, dtype=float).reshape(-1, 3))

    @property
    def threshold(self) -> float:
        return math.sin(self.limit_rad) + 1e-12

    def term(self, overhang_m2: float | np.ndarray) -> float | np.ndarray:
        """The cost term of a tree whose leaves have ``overhang_m2`` of least unsupported overhang in all."""
        return self.weight * overhang_m2 / self.surface

    def register(self, piece: Piece, bounds: Bounds) -> None:
        """Record the cut planes of ``piece``'s path (root first); pieces met first as the root have none."""
        self._bounds.setdefault(id(piece), (piece, tuple(bounds)))

    def bounds(self, piece: Piece) -> Bounds:
        """The cut planes of ``piece``'s path, as registered."""
        return self._bounds[id(piece)][1] if id(piece) in self._bounds else ()

    def value(self, piece: Piece) -> float:
        """The piece's least unsupported overhang area over its candidate directions, m^2 (cached)."""
        return self._geometry_of(piece).value

    def total(self, pieces: list[Piece] | tuple[Piece, ...]) -> float:
        """The sum of :meth:`value` over ``pieces`` (in the order given, so trees sum alike)."""
        return float(sum(self.value(p) for p in pieces))

    def _geometry_of(self, piece: Piece) -> _Geometry:
        key = id(piece)
        if key not in self._geometry:
            self._geometry[key] = (piece, self._measure(piece))
        return self._geometry[key][1]

    def _measure(self, piece: Piece) -> _Geometry:
        mesh = piece.solid.to_mesh64()
        verts = np.asarray(mesh.vert_properties, dtype=float)[:, :3]
        tri = verts[np.asarray(mesh.tri_verts, dtype=np.int64)]
        cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        double = np.linalg.norm(cross, axis=1)
        area = 0.5 * double
        normals = cross / np.where(double > 0, double, 1.0)[:, None]
        rests = (tri[:, :, 2] < self.ground_z + _PLANE_TOL).all(axis=1) & (normals[:, 2] < 0)
        base = np.array(VERTICAL)
        found = False
        for n, offset, side in reversed(self.bounds(piece)):
            on = (np.abs(tri @ np.asarray(n) - offset) < _PLANE_TOL).all(axis=1)
            rests |= on
            if not found and side > 0 and area[on & (normals @ np.asarray(n) < -1 + 1e-6)].sum() > 1e-10:
                base, found = np.asarray(n, dtype=float), True  # the plan's base: the last cut it rests on
        free = np.where(rests, 0.0, area)
        dirs = np.vstack([VERTICAL, base, self.cones])
        over = -_dots(normals, dirs) > self.threshold
        return _Geometry(tri, normals, free, base, float(np.einsum("f,fk->k", free, over).min()))

    def split(self, piece: Piece, normal_index: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Predicted least unsupported overhang (m^2) of the sides below and above each candidate cut
        n.x = offset of ``piece`` (n = ``cut_normals[normal_index]``), each (C,); cached per call site's
        arrays (see the module docstring for what is exact)."""
        key = (id(piece), id(normal_index), id(offsets))
        if key not in self._splits:
            self._splits[key] = (piece, normal_index, offsets, self._predict(piece, normal_index, offsets))
        return self._splits[key][3]

    def _predict(self, piece: Piece, normal_index: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        geo = self._geometry_of(piece)
        idx = np.asarray(normal_index, dtype=np.int64)
        off = np.asarray(offsets, dtype=float)
        c = idx.size
        # columns: vertical and the cones (every piece's), the leaf's base normal, then the cut normals
        dirs = np.vstack([VERTICAL, self.cones, geo.base, self.cut_normals])
        k = 1 + self.cones.shape[0]
        weights = geo.free[:, None] * (-_dots(geo.normals, dirs) > self.threshold)  # (F, D) overhanging area
        rows = weights.any(axis=1)
        side_below, side_above = np.zeros(c), np.zeros(c)
        if c == 0 or not rows.any():
            return side_below, side_above
        weights, tri, normals = weights[rows], geo.tri[rows], geo.normals[rows]
        totals = weights.sum(axis=0)
        per_batch = max(1, _PAIRS_PER_BATCH // len(tri))
        for m in np.unique(idx):
            cols = np.nonzero(idx == m)[0]
            n = self.cut_normals[m]
            use = np.r_[np.arange(k + 1), k + 1 + m]  # the directions either side may print along
            w = weights[:, use]
            heights, up = np.einsum("tvc,c->tv", tri, n), np.einsum("tc,c->t", normals, n) > 0
            for s in range(0, cols.size, per_batch):
                part = cols[s:s + per_batch]
                t = off[part]
                on = (np.abs(heights[:, :, None] - t[None, None, :]) < _PLANE_TOL).all(axis=1)  # (T, C)
                below = np.einsum("tc,td->cd", np.where(on, 0.0, fraction_below(heights, t, up)), w)
                # faces in the cut plane rest on the other side (or are its base): on neither side's count
                above = np.clip(totals[use][None, :] - below - np.einsum("tc,td->cd", on.astype(float), w), 0.0, None)
                side_below[part] = below[:, : k + 1].min(axis=1)  # vertical, cones, the leaf's base normal
                side_above[part] = np.minimum(above[:, :k].min(axis=1), above[:, k + 1])  # ... the cut's normal
        return side_below, side_above

