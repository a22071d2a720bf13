"""Hand-built chunk plans with known rests-on graphs: slab stacks, rows of blocks, towers in a grid."""

from __future__ import annotations


import numpy as np
import pytest
import trimesh

from aerial_print_env.geometry.plan import BSPNode, Chunk, ChunkPlan, Plane
from aerial_print_env.planning.dependencies import tree_bounds
from aerial_print_env.planning.problem import Problem

Z_UP = (0.0, 0.0, 1.0)
X_UP = (1.0, 0.0, 0.0)


def box(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> trimesh.Trimesh:
    return trimesh.creation.box(bounds=np.array([lo, hi], dtype=float))


def leaf(cid: int) -> BSPNode:
    return BSPNode(chunk_id=cid)


def node(plane: Plane, negative: tuple[BSPNode, ...], positive: tuple[BSPNode, ...]) -> BSPNode:
    return BSPNode(plane=plane, negative=negative, positive=positive)


def plan_from_tree(tree: BSPNode, meshes: dict[int, trimesh.Trimesh], capacity_l: float = 100.0,
                   n_uavs: int = 8, phi_max: float = np.radians(45)) -> ChunkPlan:
    """A ChunkPlan whose chunks are ``meshes``, ordered and bounded by ``tree``."""
    bounds = tree_bounds(tree)
    order = [n.chunk_id for n in tree.leaves_in_order()]
    chunks = []
    for k, cid in enumerate(order):
        path = bounds[cid]
        base = next((p for p, s in reversed(path) if s > 0), None)
        chunks.append(Chunk(id=cid, mesh=meshes[cid], volume_m3=float(meshes[cid].volume), order=k,
                            base_plane=base, bounds=path))
    total = sum(c.volume_m3 for c in chunks)
    return ChunkPlan(chunks=tuple(chunks), tree=tree, feasible=True, cost=0.0, cv=0.0, mesh_volume_m3=total,
                     capacities_m3=(capacity_l * 1e-3,) * n_uavs, phi_max=float(phi_max))


def slab_stack(n: int, size: float = 0.2, height: float = 0.06) -> ChunkPlan:
    """n slabs stacked by horizontal cuts: the rests-on graph is the chain 0 -> 1 -> ... -> n-1."""
    meshes = {i: box((0, 0, i * height), (size, size, (i + 1) * height)) for i in range(n)}
    tree: BSPNode = leaf(n - 1)
    for i in reversed(range(n - 1)):
        tree = node(Plane(Z_UP, (0.0, 0.0, (i + 1) * height)), (leaf(i),), (tree,))
    return plan_from_tree(tree, meshes)


def block_row(n: int, width: float = 0.1, height: float = 0.1) -> ChunkPlan:
    """n blocks side by side on the ground, split by vertical cuts: no rests-on edges."""
    meshes = {i: box((i * width, 0, 0), ((i + 1) * width, width, height)) for i in range(n)}
    tree: BSPNode = leaf(n - 1)
    for i in reversed(range(n - 1)):
        tree = node(Plane(X_UP, ((i + 1) * width, 0.0, 0.0)), (leaf(i),), (tree,))
    return plan_from_tree(tree, meshes)


def tower_grid(nx_: int, ny: int, levels: int, spacing: float, size: float = 0.2, height: float = 0.05,
               **kw: object) -> ChunkPlan:
    """Towers of ``levels`` blocks on a grid; each horizontal cut leaves one piece per tower on each side."""
    towers = [(i * spacing, j * spacing) for i in range(nx_) for j in range(ny)]
    meshes, ids = {}, {}
    for lev in range(levels):
        for t, (x, y) in enumerate(towers):
            cid = lev * len(towers) + t
            ids[lev, t] = cid
            meshes[cid] = box((x, y, lev * height), (x + size, y + size, (lev + 1) * height))
    tree: tuple[BSPNode, ...] = tuple(leaf(ids[levels - 1, t]) for t in range(len(towers)))
    for lev in reversed(range(levels - 1)):
        tree = (node(Plane(Z_UP, (0.0, 0.0, (lev + 1) * height)),
                     tuple(leaf(ids[lev, t]) for t in range(len(towers))), tree),)
    if len(tree) > 1:  # one level of several towers: a cut above them all holds the pieces
        tree = (node(Plane(Z_UP, (0.0, 0.0, levels * height)), tree, ()),)
    return plan_from_tree(tree[0], meshes, **kw)  # type: ignore[arg-type]


def assert_valid_schedule(tg, schedule=None, tol: float = 1e-6) -> None:
    """Every promise of a schedule, checked directly from its slots (independent of planning.validate)."""
    sch = tg.schedule if schedule is None else schedule
    slot = {s.chunk_id: s for s in sch.slots}
    task = {t.id: t for t in tg.tasks}
    assert set(slot) == set(task)
    for a, b in tg.edges:  # every dependency respected
        assert slot[b].start_s >= slot[a].end_s - tol, (a, b)
    for t in tg.tasks:
        s = slot[t.id]
        assert s.depart_s >= -tol
        assert s.start_s - s.depart_s >= t.transit_s[s.uav] - tol
        assert s.end_s - s.start_s == pytest.approx(t.print_s, rel=1e-9)
        assert s.return_s - s.end_s >= t.transit_s[s.uav] - tol
    for q in range(tg.n_uavs):  # no UAV does two jobs at once, nor carries more than it can
        jobs = sorted((s for s in sch.slots if s.uav == q), key=lambda s: s.depart_s)
        for x, y in zip(jobs, jobs[1:]):
            assert y.depart_s >= x.return_s - tol, (q, x.chunk_id, y.chunk_id)
        assert sum(task[s.chunk_id].material_m3 for s in jobs) <= tg.capacities_m3[q] * (1 + 1e-9)
    for a, b in tg.conflicts:  # chunks closer than the separation are never printed at once
        sa, sb = slot[a], slot[b]
        assert sa.end_s <= sb.start_s + tol or sb.end_s <= sa.start_s + tol, (a, b)


def problem(print_s, preds, conflicts=(), k=2, transit=1.0, material=None, caps=None) -> Problem:
    n = len(print_s)
    nb = [set() for _ in range(n)]
    for i, j in conflicts:
        nb[i].add(j)
        nb[j].add(i)
    return Problem(np.array(print_s, float), np.full((n, k), transit), np.ones(n) if material is None else
                   np.array(material, float), np.full(k, 100.0) if caps is None else np.array(caps, float),
                   tuple(tuple(p) for p in preds), tuple(frozenset(s) for s in nb))
