"""Closing the small holes of an open mesh (``--repair``, config ``mesh_repair: true``).

Scanned meshes such as the Stanford bunny come with holes (the bunny has five in its base) and loose
triangles hanging off the surface. :func:`close_holes` drops the loose debris (open components
holding under :data:`DEBRIS_SHARE` of the faces), refuses before touching the mesh any hole whose
flat cap would cover more than ``max_hole_share`` of the surface (such a patch would be a guess at
the missing geometry, not a repair), fills the rest with MeshFix (the ``pymeshfix`` package: a
maintained wrapper of Attene's MeshFix whose hole filling triangulates each boundary loop and
refines the patch to the surrounding edge length), and checks that the result is a closed volume.

Why pymeshfix and not trimesh or manifold3d: ``trimesh.repair.fill_holes`` only closes holes of
three or four edges, and manifold3d accepts closed meshes only (it has nothing to close a hole
with). pymeshfix depends on numpy alone and ships the Stanford bunny, which the tests use.

What changed is returned as a :class:`RepairReport`: holes filled, debris removed, faces and
vertices before and after, the volume before (each hole capped by a flat fan to its centroid: the
open mesh itself encloses no volume) and after, and the largest displacement, the symmetric
Hausdorff distance between the vertex sets before and after (cheap with k-d trees): how far the
original vertices moved (MeshFix keeps them: 0) and how far the patches' new vertices lie from the
nearest original one (the bulge of the patches).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from .meshes import MeshError, edge_use_counts, open_edge_count

__all__ = ["DEBRIS_SHARE", "MAX_HOLE_SHARE", "Hole", "RepairReport", "close_holes", "find_holes"]

MAX_HOLE_SHARE = 0.05
"""Default largest hole closed: its flat cap's area as a share of the capped surface's area."""

DEBRIS_SHARE = 0.01
"""Open connected components with fewer than this share of the faces are loose debris and dropped."""

INSTALL_HINT = "pip install pymeshfix  (or: pip install 'aerial-print-env[repair]')"


@dataclass(frozen=True)
class Hole:
    """One hole: a connected set of boundary edges (usually one loop), and its flat cap."""

    edges: int
    perimeter_m: float
    cap_area_m2: float


@dataclass(frozen=True)
class RepairReport:
    """What :func:`close_holes` changed in a mesh (lengths in m, areas in m^2, volumes in m^3)."""

    name: str
    holes: tuple[Hole, ...]
    debris_components: int
    debris_faces: int
    faces_before: int
    faces_after: int
    vertices_before: int
    vertices_after: int
    volume_before_m3: float
    volume_after_m3: float
    vertex_shift_m: float
    patch_reach_m: float

    @property
    def max_displacement_m(self) -> float:
        """The symmetric Hausdorff distance between the vertex sets before and after the repair."""
        return max(self.vertex_shift_m, self.patch_reach_m)

    @property
    def holes_filled(self) -> int:
        """How many holes were closed."""
        return len(self.holes)

    def summary(self) -> str:
        """The report as the few lines the CLI prints."""
        dv = (self.volume_after_m3 - self.volume_before_m3) / self.volume_before_m3 if self.volume_before_m3 else 0.0
        sizes = ", ".join(str(h.edges) for h in sorted(self.holes, key=lambda h: -h.edges))
        lines = [
            f"repaired {self.name}: filled {_holes(self.holes_filled)} ({sizes} boundary edges)"
            + (f", removed {self.debris_components} loose components ({self.debris_faces} faces)"
               if self.debris_components else ""),
            f"  faces {self.faces_before} -> {self.faces_after} ({self.faces_after - self.faces_before:+d}),"
            f" vertices {self.vertices_before} -> {self.vertices_after}"
            f" ({self.vertices_after - self.vertices_before:+d})",
            f"  volume {self.volume_before_m3 * 1e3:.6g} L (holes capped flat) -> {self.volume_after_m3 * 1e3:.6g} L"
            f" ({dv:+.3%})",
            f"  max displacement {self.max_displacement_m * 1e3:.3g} mm (original vertices moved"
            f" {self.vertex_shift_m * 1e3:.3g} mm, new ones lie within {self.patch_reach_m * 1e3:.3g} mm"
            " of an original one)",
        ]
        return "\n".join(lines)


def _holes(n: int) -> str:
    """``'1 hole'``, ``'3 holes'``."""
    return f"{n} hole" + ("" if n == 1 else "s")


def _boundary_edges(mesh: trimesh.Trimesh) -> np.ndarray:
    """The directed edges (as wound in their face) that no other face shares, shape (k, 2)."""
    return np.asarray(mesh.edges)[edge_use_counts(mesh) == 1]


def _caps(mesh: trimesh.Trimesh, boundary: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Per hole: its boundary edges and its cap, a fan of triangles (3, 3) from the edges to their centroid.

    Each cap triangle runs the boundary edge backwards, as the missing neighbouring face would, so a
    mesh wound outwards stays wound outwards with its caps.
    """
    groups = trimesh.graph.connected_components(boundary, min_len=1)
    vertex_hole = np.full(len(mesh.vertices), -1)
    for i, g in enumerate(groups):
        vertex_hole[g] = i
    hole_of_edge = vertex_hole[boundary[:, 0]]
    edge_sets, caps = [], []
    for i, g in enumerate(groups):
        e = boundary[hole_of_edge == i]
        centre = mesh.vertices[g].mean(axis=0)
        tri = np.stack([mesh.vertices[e[:, 1]], mesh.vertices[e[:, 0]], np.broadcast_to(centre, (len(e), 3))], axis=1)
        edge_sets.append(e)
        caps.append(tri)
    return edge_sets, caps


def find_holes(mesh: trimesh.Trimesh) -> list[Hole]:
    """The holes of ``mesh``: its boundary edges grouped by connectivity, each with its flat cap's area."""
    boundary = _boundary_edges(mesh)
    if len(boundary) == 0:
        return []
    edge_sets, caps = _caps(mesh, boundary)
    holes = []
    for e, tri in zip(edge_sets, caps):
        perimeter = float(np.linalg.norm(mesh.vertices[e[:, 1]] - mesh.vertices[e[:, 0]], axis=1).sum())
        area = float(trimesh.triangles.area(tri).sum())
        holes.append(Hole(edges=len(e), perimeter_m=perimeter, cap_area_m2=area))
    return holes


def _capped_volume(mesh: trimesh.Trimesh) -> float:
    """The volume of ``mesh`` with every hole closed by its flat cap (divergence theorem)."""
    boundary = _boundary_edges(mesh)
    tris = mesh.triangles
    if len(boundary):
        tris = np.concatenate([tris, *_caps(mesh, boundary)[1]])
    return float(abs(np.einsum("ij,ij->i", tris[:, 0], np.cross(tris[:, 1], tris[:, 2])).sum()) / 6.0)


def _drop_debris(mesh: trimesh.Trimesh) -> tuple[trimesh.Trimesh, int, int]:
    """``mesh`` without its open components holding under :data:`DEBRIS_SHARE` of the faces."""
    labels = trimesh.graph.connected_component_labels(mesh.face_adjacency, node_count=len(mesh.faces))
    sizes = np.bincount(labels)
    if len(sizes) < 2:
        return mesh, 0, 0
    boundary_faces = np.zeros(len(mesh.faces), dtype=bool)
    boundary_faces[mesh.edges_face[edge_use_counts(mesh) != 2]] = True
    open_component = np.bincount(labels, weights=boundary_faces, minlength=len(sizes)) > 0
    debris = open_component & (sizes < DEBRIS_SHARE * len(mesh.faces))
    if not debris.any() or debris.all():  # all fragments: nothing is the body, so nothing is debris
        return mesh, 0, 0
    keep = ~debris[labels]
    out = trimesh.Trimesh(mesh.vertices.copy(), mesh.faces[keep], process=False)
    out.remove_unreferenced_vertices()
    return out, int(debris.sum()), int((~keep).sum())


def _import_pymeshfix() -> object:
    """The pymeshfix module, or a :class:`MeshError` that says how to install it."""
    try:
        import pymeshfix
    except ImportError as exc:
        raise MeshError(f"closing holes (--repair, mesh_repair: true) needs the pymeshfix package: {INSTALL_HINT}"
                        ) from exc
    return pymeshfix


def close_holes(mesh: trimesh.Trimesh, name: str = "mesh",
                max_hole_share: float = MAX_HOLE_SHARE) -> tuple[trimesh.Trimesh, RepairReport]:
    """Close the small holes of ``mesh`` (already merged and cleaned) and report what changed.

    Raises :class:`MeshError` when a hole is larger than ``max_hole_share`` of the surface (the mesh
    is left as it is), when pymeshfix is missing, or when the result is still not closed.
    """
    pymeshfix = _import_pymeshfix()
    start = trimesh.Trimesh(np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces), process=False)
    start, debris_components, debris_faces = _drop_debris(start)
    holes = find_holes(start)
    if open_edge_count(start) and not holes:
        raise MeshError(f"{name}: not a closed volume: {open_edge_count(start)} non-manifold edges"
                        " (shared by more than two faces) and no hole to fill; --repair cannot fix that")
    surface = float(start.area) + sum(h.cap_area_m2 for h in holes)
    too_big = [h for h in holes if h.cap_area_m2 > max_hole_share * surface]
    if too_big:
        worst = max(too_big, key=lambda h: h.cap_area_m2)
        raise MeshError(
            f"{name}: not a closed volume: {open_edge_count(start)} open edges in {_holes(len(holes))};"
            f" {len(too_big)} too large to close safely (largest: {worst.edges} edges,"
            f" {worst.cap_area_m2 / surface:.1%} of the surface; --repair closes holes up to"
            f" {max_hole_share:.1%}, config mesh_repair_max_hole): model the missing surface instead"
        )
    fixer = pymeshfix.PyTMesh()
    fixer.set_quiet(True)
    fixer.load_array(np.ascontiguousarray(start.vertices, dtype=np.float64),
                     np.ascontiguousarray(start.faces, dtype=np.int32))
    fixer.fill_small_boundaries(0, True)
    vertices, faces = fixer.return_arrays()
    out = trimesh.Trimesh(np.asarray(vertices, dtype=float), np.asarray(faces, dtype=np.int64), process=False)
    remaining = open_edge_count(out)
    if remaining:
        raise MeshError(f"{name}: still not a closed volume after hole filling ({_holes(len(holes))} found):"
                        f" {remaining} open or non-manifold edges remain")
    there = cKDTree(start.vertices).query(out.vertices)[0]
    back = cKDTree(out.vertices).query(start.vertices)[0]
    report = RepairReport(
        name=name,
        holes=tuple(holes),
        debris_components=debris_components,
        debris_faces=debris_faces,
        faces_before=len(mesh.faces),
        faces_after=len(out.faces),
        vertices_before=len(mesh.vertices),
        vertices_after=len(out.vertices),
        volume_before_m3=_capped_volume(start),
        volume_after_m3=abs(float(out.volume)),
        vertex_shift_m=float(back.max(initial=0.0)),
        patch_reach_m=float(there.max(initial=0.0)),
    )
    return out, report
