"""Loading, validating and safely repairing the meshes the chunker accepts.

The chunker only works on closed volumes: a mesh must have finite coordinates, be watertight,
have consistently wound faces and a positive volume. What is safe to repair is repaired (merging
duplicate vertices, dropping degenerate and duplicate faces, making the winding consistent and the
normals point outwards); a mesh that is still not a closed volume is refused with a
:class:`MeshError` that names the defect. Closing holes changes the geometry, so it is done only on
request (``fill_holes`` / ``repair``: the CLI's ``--repair``, the config's ``mesh_repair``), by
:func:`aerial_print_env.geometry.repair.close_holes`, whose report lands in ``mesh.metadata["repair"]``.
"""

from __future__ import annotations

from pathlib import Path

import manifold3d
import numpy as np
import trimesh

__all__ = ["MeshError", "load_mesh", "validate_mesh", "open_edge_count", "edge_use_counts", "to_manifold",
           "from_manifold", "UNITS"]

UNITS = {"m": 1.0, "mm": 1e-3}
_FORMATS = (".stl", ".obj", ".ply")


class MeshError(ValueError):
    """A mesh is not a closed, consistently wound volume of positive size (and could not be repaired)."""


def load_mesh(path: str | Path, units: str = "m", repair: bool = False,
              max_hole_share: float | None = None, base_cut: float = 0.0) -> trimesh.Trimesh:
    """Read an STL, OBJ or PLY file in ``units`` (m or mm) into a validated mesh in metres.

    With ``repair`` small holes are closed (see :func:`validate_mesh`'s ``fill_holes``); with
    ``base_cut`` > 0 (m) the base is then cut flat that far above the lowest point
    (:func:`aerial_print_env.geometry.base.flatten_base`).
    """
    path = Path(path)
    if units not in UNITS:
        raise MeshError(f"mesh units must be one of {list(UNITS)}, got {units!r}")
    if path.suffix.lower() not in _FORMATS:
        raise MeshError(f"mesh file {path} has format {path.suffix!r}; supported: {', '.join(_FORMATS)}")
    if not path.is_file():
        raise FileNotFoundError(f"mesh file not found: {path}")
    loaded = trimesh.load(path, force="mesh", process=False)
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise MeshError(f"mesh file {path} holds no triangles")
    mesh = trimesh.Trimesh(np.asarray(loaded.vertices, dtype=float) * UNITS[units], loaded.faces, process=False)
    mesh = validate_mesh(mesh, name=str(path), fill_holes=repair, max_hole_share=max_hole_share)
    if base_cut > 0:
        from .base import flatten_base

        report = mesh.metadata.get("repair")
        mesh = flatten_base(mesh, base_cut, name=str(path))
        if report is not None:
            mesh.metadata["repair"] = report
    return mesh


def _undirected_edges(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    """Each of ``mesh.edges`` (three per face) as an index into the undirected edges, and how many
    faces share each undirected edge.

    The edges are keyed as one integer each: a 1-d unique is many times faster than
    ``np.unique(axis=0)`` on a scanned mesh of 100k faces.
    """
    edges = np.asarray(mesh.edges_sorted, dtype=np.int64)
    if len(edges) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    keys = edges[:, 0] * (int(edges.max()) + 1) + edges[:, 1]
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    return inverse.reshape(-1), counts


def edge_use_counts(mesh: trimesh.Trimesh) -> np.ndarray:
    """For each of ``mesh.edges`` (three per face), how many faces share that edge (2 on a closed mesh)."""
    inverse, counts = _undirected_edges(mesh)
    return counts[inverse]


def open_edge_count(mesh: trimesh.Trimesh) -> int:
    """Number of (undirected) edges not shared by exactly two faces."""
    return int(np.count_nonzero(_undirected_edges(mesh)[1] != 2))


def validate_mesh(mesh: trimesh.Trimesh, name: str = "mesh", repair: bool = True,
                  fill_holes: bool = False, max_hole_share: float | None = None) -> trimesh.Trimesh:
    """Check (and with ``repair`` safely fix) that ``mesh`` is a closed volume; a new mesh is returned.

    With ``fill_holes`` an open mesh has its small holes closed
    (:func:`aerial_print_env.geometry.repair.close_holes`) instead of being refused; what changed is
    in the returned mesh's ``metadata["repair"]`` (a :class:`~aerial_print_env.geometry.repair.RepairReport`).
    ``max_hole_share`` bounds the holes closed (default
    :data:`~aerial_print_env.geometry.repair.MAX_HOLE_SHARE`); a larger one is refused.
    """
    vertices = np.asarray(mesh.vertices, dtype=float)
    faces = np.asarray(mesh.faces)
    if len(faces) == 0:
        raise MeshError(f"{name}: the mesh has no faces")
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        raise MeshError(f"{name}: {int(bad.sum())} vertices have non-finite coordinates (NaN or inf)")
    out = trimesh.Trimesh(vertices.copy(), faces.copy(), process=False)
    if repair:
        out.merge_vertices(merge_tex=True, merge_norm=True)
        out.update_faces(out.nondegenerate_faces(height=1e-12))
        out.update_faces(out.unique_faces())
        out.remove_unreferenced_vertices()
    report = None
    open_edges = open_edge_count(out)
    if open_edges and fill_holes:
        from .repair import MAX_HOLE_SHARE, close_holes

        out, report = close_holes(out, name, MAX_HOLE_SHARE if max_hole_share is None else max_hole_share)
    elif open_edges:
        raise MeshError(
            f"{name}: not a closed volume: {open_edges} open or non-manifold edges"
            " (edges not shared by exactly two faces); close the holes before chunking,"
            " or let --repair (config: mesh_repair: true) close small ones"
        )
    if repair and not out.is_winding_consistent:
        trimesh.repair.fix_winding(out)
    if not out.is_winding_consistent:
        raise MeshError(f"{name}: the faces' winding is inconsistent and could not be repaired")
    if repair:
        trimesh.repair.fix_inversion(out, multibody=True)
    volume = float(out.volume)
    if not volume > 0:
        raise MeshError(f"{name}: the mesh encloses no positive volume (volume {volume:.6g} m^3)")
    if report is not None:
        out.metadata["repair"] = report
    return out


def to_manifold(mesh: trimesh.Trimesh) -> manifold3d.Manifold:
    """The manifold3d solid of a closed trimesh (double precision)."""
    m = manifold3d.Manifold(
        manifold3d.Mesh64(
            vert_properties=np.ascontiguousarray(mesh.vertices, dtype=np.float64),
            tri_verts=np.ascontiguousarray(mesh.faces, dtype=np.uint64),
        )
    )
    status = m.status()
    if status != manifold3d.Error.NoError:
        raise MeshError(f"manifold3d refused the mesh: {status.name}")
    return m


def from_manifold(solid: manifold3d.Manifold) -> trimesh.Trimesh:
    """A trimesh of a manifold3d solid (vertices in double precision)."""
    mesh = solid.to_mesh64()
    vertices = np.asarray(mesh.vert_properties, dtype=float)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64)
    return trimesh.Trimesh(vertices, faces, process=False)
