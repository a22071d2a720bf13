"""The rests-on DAG: chunk B depends on chunk A when B sits on a cut face of A.

Two chunks touch across a cut plane when A lies on its negative side and B on its positive side
and the faces of both meshes lying on that plane overlap with positive area. The overlap is
computed from the cut faces themselves (projected into the plane's 2D frame and unioned with
shapely), never from bounding boxes, so chunks that merely share a plane but sit side by side
get no edge.
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import numpy as np
import shapely
import trimesh
from shapely.geometry.base import BaseGeometry

from ..geometry.plan import BSPNode, Chunk, ChunkPlan, Plane
from .errors import PlanningError

_NORMAL_TOL = 1e-6


def plane_frame(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An orthonormal frame (u, v, n) with n the unit plane normal; u, v span the plane."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(n, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u), n


def faces_on_plane(mesh: trimesh.Trimesh, plane: Plane, outward_sign: int, tol: float) -> BaseGeometry:
    """The union, in the plane's 2D frame, of the mesh faces lying on ``plane`` with outward normal
    ``outward_sign * n`` (+1: the mesh lies below the plane, -1: above)."""
    u, v, n = plane_frame(plane.n)
    p = plane.p
    d = (mesh.vertices - p) @ n
    on = np.abs(d[mesh.faces]).max(axis=1) <= tol
    facing = (mesh.face_normals @ n) * outward_sign > 1.0 - 1e-3
    tri = mesh.vertices[mesh.faces[on & facing]] - p
    if len(tri) == 0:
        return shapely.Polygon()
    coords = np.stack([tri @ u, tri @ v], axis=-1)
    polys = shapely.polygons(coords)
    polys = polys[shapely.area(polys) > 0.0]
    if len(polys) == 0:
        return shapely.Polygon()
    return shapely.make_valid(shapely.union_all(polys, grid_size=None))


def tree_bounds(tree: BSPNode) -> dict[int, tuple[tuple[Plane, int], ...]]:
    """For every leaf of the BSP tree, the cuts on its root-to-leaf path and the side it lies on."""
    out: dict[int, tuple[tuple[Plane, int], ...]] = {}

    def walk(node: BSPNode, path: tuple[tuple[Plane, int], ...]) -> None:
        if node.is_leaf:
            if node.chunk_id is not None:
                out[node.chunk_id] = path
            return
        for child in node.negative:
            walk(child, path + ((node.plane, -1),))  # type: ignore[arg-type]
        for child in node.positive:
            walk(child, path + ((node.plane, +1),))  # type: ignore[arg-type]

    walk(tree, ())
    return out


def _chunk_bounds(plan: ChunkPlan) -> dict[int, tuple[tuple[Plane, int], ...]]:
    from_tree = tree_bounds(plan.tree)
    return {c.id: (c.bounds if c.bounds else from_tree.get(c.id, ())) for c in plan.chunks}


@dataclass(frozen=True)
class _PlaneKey:
    normal: np.ndarray
    offset: float


def _same_plane(a: _PlaneKey, plane: Plane, tol: float) -> bool:
    n = plane.n / np.linalg.norm(plane.n)
    return bool(np.linalg.norm(a.normal - n) < _NORMAL_TOL and abs(a.offset - float(n @ plane.p)) <= tol)


def _group_planes(
    bounds: dict[int, tuple[tuple[Plane, int], ...]], tol: float
) -> list[tuple[Plane, list[tuple[int, int]]]]:
    """Geometrically equal cut planes grouped, each with the (chunk id, side) pairs lying on it."""
    groups: list[tuple[_PlaneKey, Plane, list[tuple[int, int]]]] = []
    for cid, path in bounds.items():
        for plane, side in path:
            for key, _, members in groups:
                if _same_plane(key, plane, tol):
                    members.append((cid, side))
                    break
            else:
                n = plane.n / np.linalg.norm(plane.n)
                groups.append((_PlaneKey(n, float(n @ plane.p)), plane, [(cid, side)]))
    return [(plane, members) for _, plane, members in groups]


def ground_contact_area(mesh: trimesh.Trimesh, ground_z: float, tol: float) -> float:
    """Area of the mesh's downward faces lying on the ground plane z = ``ground_z``, m^2."""
    ground = Plane((0.0, 0.0, 1.0), (0.0, 0.0, ground_z))
    return float(faces_on_plane(mesh, ground, -1, tol).area)


def build_dependency_graph(plan: ChunkPlan, plane_tol: float = 1e-6, area_tol: float = 1e-6) -> nx.DiGraph:
    """The rests-on DAG of a plan: nodes are chunk ids (attributes ``order``, ``ground``,
    ``ground_area``), an edge A -> B (attribute ``area``, m^2) when B rests on a cut face of A.

    The side of a cut that lies below it (the negative side for the chunker's upward normals)
    carries the side above; a vertical cut carries nothing. A chunk that touches the ground and
    rests on no cut face depends on nothing. A tilted cut can
    leave a chunk that touches the ground and also rests on a cut face; it depends on the chunk
    below that face, since printing it first would leave that part of it unsupported. A chunk that
    touches neither raises :class:`PlanningError`.
    """
    if not plan.chunks:
        raise PlanningError("the plan has no chunks to schedule")
    chunks: dict[int, Chunk] = {c.id: c for c in plan.chunks}
    if len(chunks) != len(plan.chunks):
        raise PlanningError(f"the plan repeats chunk ids: {[c.id for c in plan.chunks]}")
    ground_z = min(float(c.mesh.bounds[0, 2]) for c in plan.chunks)
    scale = max(float(np.abs(c.mesh.bounds).max()) for c in plan.chunks)
    plane_tol = max(plane_tol, 1e-6 * scale)  # meshes read back from STL hold float32 vertices
    graph = nx.DiGraph()
    for c in plan.chunks:
        area = ground_contact_area(c.mesh, ground_z, plane_tol)
        graph.add_node(c.id, order=c.order, ground=area > area_tol, ground_area=area)

    for plane, members in _group_planes(_chunk_bounds(plan), plane_tol):
        up = float(plane.n[2] / np.linalg.norm(plane.n))
        if abs(up) <= _NORMAL_TOL:
            continue  # a vertical cut: the chunks on its two sides stand side by side
        lower = -1 if up > 0 else +1  # the side below the cut carries the side above it
        below = {cid: faces_on_plane(chunks[cid].mesh, plane, -lower, plane_tol) for cid, s in members if s == lower}
        above = {cid: faces_on_plane(chunks[cid].mesh, plane, lower, plane_tol) for cid, s in members if s == -lower}
        below = {k: g for k, g in below.items() if not g.is_empty}
        above = {k: g for k, g in above.items() if not g.is_empty}
        for a, ga in below.items():
            for b, gb in above.items():
                if a == b or not ga.intersects(gb):
                    continue
                area = float(ga.intersection(gb).area)
                if area > area_tol:
                    prev = graph.edges[a, b]["area"] if graph.has_edge(a, b) else 0.0
                    graph.add_edge(a, b, area=prev + area)

    floating = [cid for cid in graph if not graph.nodes[cid]["ground"] and graph.in_degree(cid) == 0]
    if floating:
        raise PlanningError(
            f"chunk(s) {floating} rest on neither the ground (z = {ground_z:.6g} m) nor a cut face of"
            f" another chunk (contact area tolerance {area_tol:g} m^2); a part that touches the ground at a"
            f" point or a line needs a flat base: cut it with --base-cut MM (config mesh_base_cut)"
        )
    return graph


def check_print_order(graph: nx.DiGraph, order: list[int] | tuple[int, ...]) -> None:
    """Raise :class:`PlanningError` unless ``order`` (chunk ids) is a topological order of ``graph``."""
    if not nx.is_directed_acyclic_graph(graph):
        cycle = nx.find_cycle(graph)
        raise PlanningError(f"the rests-on graph has a cycle: {[e[0] for e in cycle]}")
    if sorted(order) != sorted(graph.nodes):
        raise PlanningError(f"the print order {list(order)} does not list the chunks {sorted(graph.nodes)} once each")
    pos = {cid: i for i, cid in enumerate(order)}
    for a, b in graph.edges:
        if pos[a] > pos[b]:
            raise PlanningError(
                f"the print order {list(order)} prints chunk {b} before chunk {a}, which it rests on"
                " (the BSP in-order sequence must be a topological order of the rests-on DAG)"
            )


def print_order(plan: ChunkPlan) -> list[int]:
    """The plan's chunk ids in print order (its ``order`` field, the BSP in-order sequence)."""
    return [c.id for c in sorted(plan.chunks, key=lambda c: c.order)]
