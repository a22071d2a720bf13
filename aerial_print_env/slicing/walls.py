"""Walls (perimeters) of a layer: closed loops a bead apart inside each island's contour.

Wall i's centreline is the contour offset inwards by (i + 1/2) bead widths (shapely negative
buffers with mitred corners), so the outer bead's edge lies on the contour; what is left inside
the innermost bead's inner edge is the infill area.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from .toolpath import MoveType


@dataclass(frozen=True, eq=False)
class Island:
    """One connected piece of a layer: its outline, wall loops per depth (outermost first), infill area."""

    outline: np.ndarray
    walls: tuple[tuple[np.ndarray, ...], ...]
    infill_area: BaseGeometry

    @staticmethod
    def kind(depth: int) -> MoveType:
        """The move type of the loops at wall ``depth`` (0: the outer wall)."""
        return MoveType.WALL_OUTER if depth == 0 else MoveType.WALL_INNER


def polygons(geom: BaseGeometry) -> list[shapely.Polygon]:
    """The non-empty polygons of a (multi)polygon or collection."""
    if geom.is_empty:
        return []
    if isinstance(geom, shapely.Polygon):
        return [geom]
    return [p for g in getattr(geom, "geoms", ()) for p in polygons(g)]


def _inset(geom: BaseGeometry, distance: float) -> BaseGeometry:
    return geom.buffer(-distance, join_style="mitre", mitre_limit=5.0) if distance > 0 else geom


def _rings(geom: BaseGeometry) -> list[np.ndarray]:
    """Closed rings (first point repeated at the end) of every polygon of ``geom``."""
    out = []
    for poly in polygons(geom):
        for ring in (poly.exterior, *poly.interiors):
            xy = np.asarray(ring.coords)[:, :2]
            if len(xy) >= 4:
                out.append(xy)
    return out


def islands(region: BaseGeometry, bead_width: float, n_walls: int) -> list[Island]:
    """Split a layer's region into islands and lay ``n_walls`` loops inside each."""
    out = []
    for poly in polygons(region):
        loops: list[tuple[np.ndarray, ...]] = []
        for i in range(n_walls):
            rings = _rings(_inset(poly, (i + 0.5) * bead_width))
            if not rings:
                break
            loops.append(tuple(rings))
        out.append(Island(outline=np.asarray(poly.exterior.coords)[:, :2], walls=tuple(loops),
                          infill_area=_inset(poly, n_walls * bead_width)))
    return out
