"""The chunker's public entry point: a closed mesh and a config in, a :class:`ChunkPlan` out."""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np
import trimesh

from ..config import Config, SearchConfig
from .cost import coefficient_of_variation
from .meshes import from_manifold, to_manifold, validate_mesh
from .plan import BSPNode, Chunk, ChunkPlan, Plane
from .search import SearchResult, Tree, TreeNode, beam_search

__all__ = ["chunk_mesh", "plan_from_search", "resting_area"]

_GROUND_TOL = 1e-6  # m


def chunk_mesh(
    mesh: trimesh.Trimesh,
    config: Config | None = None,
    *,
    seed: int | None = None,
    on_round: Callable[[int, Tree], None] | None = None,
) -> ChunkPlan:
    """Split a closed mesh into chunks the fleet of ``config`` can print (beam search over planar cuts)."""
    config = config if config is not None else Config()
    search = config.search
    if seed is not None:
        search = replace(search, seed=int(seed))
    mesh = validate_mesh(mesh)
    result = beam_search(to_manifold(mesh), config.fleet, search, on_round=on_round,
                         separation=_separation(config, search), slicer=config.slicer)
    return plan_from_search(result, float(mesh.volume), float(mesh.bounds[0][2]), search.seed,
                            config.fleet.capacities_m3)


def _separation(config: Config, search: SearchConfig) -> float | None:
    """The scheduler's separation distance D (m), for the schedule-aware cost term when it is on."""
    if search.weight_concurrency <= 0.0 or search.separation_m > 0:
        return None
    from .separation import separation  # the scheduler's own rule, so both agree on D

    phi_max = search.phi_max(config.fleet.extruder.phi_extr)
    return separation(config.fleet, phi_max, config.schedule.max_body_tilt_deg).distance


def _bsp(node: TreeNode, ids: dict[int, int]) -> BSPNode:
    if node.piece is not None:
        return BSPNode(chunk_id=ids[id(node.piece)])
    return BSPNode(
        plane=node.plane,
        negative=tuple(_bsp(c, ids) for c in node.negative),
        positive=tuple(_bsp(c, ids) for c in node.positive),
    )


def _path_planes(root: TreeNode, path: tuple[tuple[int, int], ...]) -> tuple[tuple[Plane, int], ...]:
    out = []
    node = root
    for side, index in path:
        out.append((node.plane, 1 if side else -1))
        node = (node.positive if side else node.negative)[index]
    return tuple(out)  # type: ignore[arg-type]


def resting_area(mesh: trimesh.Trimesh, plane: Plane, tol: float = 1e-9) -> float:
    """Area (m^2) of the mesh's faces that lie on ``plane`` facing down its normal (the chunk's footprint on it)."""
    dist = np.abs(plane.signed_distance(mesh.vertices))[mesh.faces].max(axis=1)
    down = mesh.face_normals @ plane.n < -1 + 1e-6
    return float(mesh.area_faces[(dist < tol) & down].sum())


def _rests_on(mesh: trimesh.Trimesh, plane: Plane) -> bool:
    return resting_area(mesh, plane) > 1e-10


def plan_from_search(
    result: SearchResult, mesh_volume_m3: float, ground_z: float, seed: int, capacities_m3: tuple[float, ...]
) -> ChunkPlan:
    """Turn the search's best tree into chunks in print order (in-order leaves, negative side first).

    A chunk's base plane is the last cut of its path where it lies on the positive side *and*
    has faces on that plane (being above a cut does not mean touching it: a leg of an arch can lie
    on the positive side of a tilted cut and still stand on the ground); with no such cut it
    rests on the ground (``base_plane`` None). ``on_ground`` says whether it also reaches the
    ground. The first chunk in print order always rests on the ground.
    """
    tree = result.tree
    ids = {id(piece): i for i, (_, piece) in enumerate(tree.leaves)}
    chunks = []
    for order, (path, piece) in enumerate(tree.leaves):
        bounds = _path_planes(tree.root, path)
        mesh = from_manifold(piece.solid)
        base = next((plane for plane, side in reversed(bounds) if side > 0 and _rests_on(mesh, plane)), None)
        chunks.append(
            Chunk(
                id=order,
                mesh=mesh,
                volume_m3=piece.volume,
                order=order,
                uav=int(result.assignment[order]),
                base_plane=base,
                bounds=bounds,
                on_ground=bool(mesh.bounds[0][2] <= ground_z + _GROUND_TOL),
            )
        )
    volumes = np.array([c.volume_m3 for c in chunks])
    return ChunkPlan(
        chunks=tuple(chunks),
        tree=_bsp(tree.root, ids),
        feasible=True,
        cost=float(tree.cost),
        cv=coefficient_of_variation(volumes),
        mesh_volume_m3=mesh_volume_m3,
        capacities_m3=tuple(capacities_m3),
        phi_max=float(result.phi_max),
        seed=seed,
    )
