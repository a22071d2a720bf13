"""A part's base cut flat: a scanned or sculpted mesh that touches the ground at a point or along a
line (the Stanford bunny's rounded base) cannot be printed from the ground up, since its first
layer has no area to stand on. As a slicer's "cut at height" does, the part is cut by a horizontal
plane ``depth`` above its lowest point, what lies below goes, and the rest is lowered onto the cut
face, which becomes its flat base."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from .cut import cut_solid
from .meshes import MeshError, from_manifold, to_manifold

__all__ = ["BaseCut", "flatten_base"]


@dataclass(frozen=True)
class BaseCut:
    """What cutting a part's base flat changed: the cut's height above the lowest point (m), the
    volume before and removed (m^3), the flat base's area (m^2) and the pieces that stand on it."""

    depth_m: float
    volume_before_m3: float
    removed_m3: float
    base_area_m2: float
    pieces: int

    def summary(self) -> str:
        """What changed, in the units a user reads (mm, L, cm^2)."""
        share = self.removed_m3 / self.volume_before_m3
        return (f"base cut flat {self.depth_m * 1e3:.3g} mm above the lowest point:"
                f" removed {self.removed_m3 * 1e3:.4g} L"
                f" ({share:.2%} of {self.volume_before_m3 * 1e3:.4g} L), base area {self.base_area_m2 * 1e4:.3g} cm^2,"
                f" {self.pieces} piece(s) standing on it; the part lowered by {self.depth_m * 1e3:.3g} mm")


def flatten_base(mesh: trimesh.Trimesh, depth: float, name: str = "mesh") -> trimesh.Trimesh:
    """``mesh`` (closed, metres) cut by the plane ``depth`` above its lowest point, the part below
    dropped and the rest lowered by ``depth`` onto its new flat base; the returned mesh's
    ``metadata["base_cut"]`` is a :class:`BaseCut`. Refuses a depth that is not positive and finite
    or that leaves nothing, naming both figures."""
    if not (np.isfinite(depth) and depth > 0):
        raise MeshError(f"{name}: the base cut's depth must be a positive number of metres, got {depth!r}")
    z = np.asarray(mesh.vertices, float)[:, 2]
    low, height = float(z.min()), float(np.ptp(z))
    if depth >= height:
        raise MeshError(f"{name}: a base cut {depth * 1e3:.4g} mm deep leaves nothing of a part"
                        f" {height * 1e3:.4g} mm tall")
    solid = to_manifold(mesh)
    res = cut_solid(solid, np.array([0.0, 0.0, 1.0]), low + depth)
    if not res.positive:
        raise MeshError(f"{name}: nothing of the part lies above the base cut at {depth * 1e3:.4g} mm")
    kept = res.positive[0].solid
    for piece in res.positive[1:]:
        kept = kept + piece.solid
    out = from_manifold(kept.translate((0.0, 0.0, -depth)))
    before = float(solid.volume())
    out.metadata["base_cut"] = BaseCut(float(depth), before, before - float(kept.volume()),
                                       _base_area(out, low), len(res.positive))
    return out


def _base_area(mesh: trimesh.Trimesh, z: float, tol: float = 1e-9) -> float:
    """The area of the faces lying flat on z (the base), facing down."""
    v = np.asarray(mesh.vertices)[np.asarray(mesh.faces)]
    flat = np.all(np.abs(v[:, :, 2] - z) < tol, axis=1) & (mesh.face_normals[:, 2] < 0)
    return float(mesh.area_faces[flat].sum())
