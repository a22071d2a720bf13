"""Plane cuts with manifold3d: both sides of a cut as closed solids, each split into its connected pieces."""

from __future__ import annotations

from dataclasses import dataclass

import manifold3d
import numpy as np
import trimesh

from .meshes import from_manifold, to_manifold
from .plan import Plane

__all__ = ["Piece", "CutResult", "cut_solid", "cut_mesh"]


@dataclass(frozen=True, eq=False)
class Piece:
    """One connected closed solid with its volume (m^3) and surface area (m^2)."""

    solid: manifold3d.Manifold
    volume: float
    area: float

    @classmethod
    def of(cls, solid: manifold3d.Manifold) -> "Piece":
        return cls(solid, float(solid.volume()), float(solid.surface_area()))

    def mesh(self) -> trimesh.Trimesh:
        return from_manifold(self.solid)


@dataclass(frozen=True, eq=False)
class CutResult:
    """The connected pieces below (negative side) and above (positive side) a plane, largest first."""

    negative: tuple[Piece, ...]
    positive: tuple[Piece, ...]
    cut_area: float
    slivers: int

    @property
    def ok(self) -> bool:
        """Both sides non-empty and no piece below the sliver threshold."""
        return bool(self.negative) and bool(self.positive) and self.slivers == 0


def _components(solid: manifold3d.Manifold, min_volume: float) -> tuple[tuple[Piece, ...], int]:
    if solid.is_empty():
        return (), 0
    parts = [Piece.of(p) for p in solid.decompose()]
    keep = [p for p in parts if p.volume >= min_volume and p.volume > 0.0]
    keep.sort(key=lambda p: (-p.volume, tuple(np.round(p.solid.bounding_box(), 12))))
    return tuple(keep), len(parts) - len(keep)


def cut_solid(
    solid: manifold3d.Manifold,
    normal: np.ndarray,
    offset: float,
    min_piece_volume: float = 0.0,
    surface_area: float | None = None,
) -> CutResult:
    """Cut ``solid`` by the plane n.x = offset; pieces under ``min_piece_volume`` are counted as slivers.

    ``surface_area`` is the solid's own, if known (it gives the cut area without recomputing it).
    """
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    pos, neg = solid.split_by_plane(tuple(map(float, n)), float(offset))
    negative, s1 = _components(neg, min_piece_volume)
    positive, s2 = _components(pos, min_piece_volume)
    total = sum(p.area for p in negative + positive)
    parent = float(solid.surface_area()) if surface_area is None else surface_area
    cut_area = max(0.0, 0.5 * (total - parent))
    return CutResult(negative, positive, cut_area, s1 + s2)


def cut_mesh(mesh: trimesh.Trimesh, plane: Plane, min_piece_volume: float = 0.0) -> CutResult:
    """Cut a closed trimesh by ``plane`` (convenience wrapper of :func:`cut_solid`)."""
    return cut_solid(to_manifold(mesh), plane.n, plane.offset, min_piece_volume)
