"""Which chunk rests on which: the faces two chunks share on a cut plane, measured geometrically.

For every cut plane, the faces of the chunks below it that lie on the plane facing up (+n) are
intersected with the faces of the chunks above it that lie on the plane facing down (-n); a
positive common area means the upper chunk is printed on top of the lower one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.ops import unary_union

from .plan import Chunk, ChunkPlan, Plane

__all__ = ["Contact", "contacts"]


@dataclass(frozen=True)
class Contact:
    """Chunk ``upper`` rests on chunk ``lower`` across ``plane`` over ``area`` m^2."""

    lower: int
    upper: int
    plane: Plane
    area: float


def _basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(n, a)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def _faces_on(chunk: Chunk, plane: Plane, facing: float, tol: float) -> np.ndarray:
    mesh = chunk.mesh
    n = plane.n
    dist = np.abs(plane.signed_distance(mesh.vertices))[mesh.faces].max(axis=1)
    aligned = (mesh.face_normals @ n) * facing > 1 - 1e-6
    sel = np.nonzero((dist < tol) & aligned)[0]
    if sel.size == 0:
        return None
    u, v = _basis(n)
    tris = mesh.triangles[sel] - plane.p
    polys = [Polygon(np.c_[t @ u, t @ v]) for t in tris]
    polys = [p for p in polys if p.area > 0]
    return unary_union(polys) if polys else None


def contacts(plan: ChunkPlan, tol: float = 1e-7, min_area: float = 1e-8) -> list[Contact]:
    """Every (lower, upper) pair of chunks that touch across a cut plane with area above ``min_area``."""
    planes: dict[tuple, Plane] = {}
    for c in plan.chunks:
        for p, _ in c.bounds:
            planes[(p.normal, p.point)] = p
    out = []
    for key, plane in planes.items():
        lower = [c for c in plan.chunks if any((p.normal, p.point) == key and s < 0 for p, s in c.bounds)]
        upper = [c for c in plan.chunks if any((p.normal, p.point) == key and s > 0 for p, s in c.bounds)]
        tops = {c.id: _faces_on(c, plane, +1.0, tol) for c in lower}
        bottoms = {c.id: _faces_on(c, plane, -1.0, tol) for c in upper}
        for lo_id, top in tops.items():
            if top is None:
                continue
            for up_id, bottom in bottoms.items():
                if bottom is None:
                    continue
                area = float(shapely.intersection(top, bottom).area)
                if area > min_area:
                    out.append(Contact(lo_id, up_id, plane, area))
    return out
