"""The chunker's beam search over BSP trees (the paper's Algorithms 1 and 2).

Each round, every open (not yet feasible) tree of the beam is extended by one cut: all
(leaf, normal, offset) candidates are ranked by the exact volume sweep (no cutting), which
predicts each extended tree's cost exactly as long as the cut leaves both sides connected. The
candidates of all trees are then taken best-first and only then cut with manifold3d (at most
``cuts_per_extension`` per tree); a cut that leaves a side in several pieces is re-ranked by its
true cost. The first ``w_outer`` distinct trees, at most ``w_inner`` per parent, form the next
beam, so trees that would be dropped are never cut. The search ends when the best
tree is feasible (its chunks can be shared among the UAVs, by exact bin packing), and fails with
:class:`SearchBoundError`, naming the best tree it found, if it reaches its round or evaluation
bound first (or the wall-clock bound, when that is explicitly turned on).

Chunk counts: the look-ahead cost aims at a chunk count k (target volume V / k). It starts at K,
the fewest equal chunks the fleet can carry; when the mesh nearly fills K tanks, a cut that leaves
a side in several pieces can force a (K + 1)-th, unequal chunk. So, while the best finished tree
has more chunks than it aimed at and a CV above ``count_cv_goal`` (or no search succeeded), the
search is rerun aiming at the next larger counts the fleet's tanks allow (at most
``extra_chunk_counts`` more), and the best finished tree of all is kept: the lowest plain CV plus
the configured chunk-count, cut-area and concurrency terms (the one cost that is comparable across
counts; on a finished tree of k chunks aimed at k it equals the look-ahead cost), the fewer chunks
winning a tie within ``tie_tolerance``. A tree of K chunks is never replaced, so configurations
whose weighted terms trade CV for fewer cuts or more concurrency keep their plan. Before it is
scored, a finished tree whose CV is above ``count_cv_goal`` is balanced (each cut slid along its
normal for equal chunks, :mod:`aerial_print_env.geometry.balance`; ``balance_iterations`` cuts per
plane at most), unless the overhang or concurrency term is on; the balanced tree is kept when it is
feasible and scores better, and when its CV reaches the goal no further count is tried.

``cost: paper`` runs the paper's search as written: plain CV, every vertex projection as an offset
(no thinning, no aimed offsets), every leaf a candidate, no cap on the cuts per tree and no
merging of symmetric copies, and the paper's stopping rule (Algorithm 1: extend the infeasible
trees until every tree of the beam is feasible, then return the lowest-cost feasible tree). Its
candidates are still ranked by the exact sweep and cut best-first (a cut whose side falls apart is
re-ranked by its true cost), which finds the paper's W_inner best unless a cut that leaves a side in
several pieces scores better than the sweep predicts for it.

Multi-DoF overhang: with ``search.weight_overhang`` > 0 every tree's cost also holds the weighted
share of the mesh's surface its leaves would print unsupported in their best build direction (see
:mod:`aerial_print_env.geometry.overhang_term`); candidates are ranked by the overhang each side is
predicted to have, from the leaf's triangles, before any cut is made. With the weight 0 (the
default) nothing of it is computed and the search is unchanged.

Trees are persistent: extending one rebuilds only the path from the root to the cut leaf and
shares every other subtree (and each leaf's solid and cached candidates) with its parent tree.
"""

from __future__ import annotations

import heapq
import math
import sys
import time
from dataclasses import dataclass, field, replace
from typing import Callable, Iterator

import manifold3d
import numpy as np

from ..config import FleetConfig, SearchConfig
from ..config.slicer import SlicerConfig
from .balance import balance_tree
from .binpack import BinPackingTimeout, pack
from .concurrency import ConcurrencyModel
from .cost import CostModel, coefficient_of_variation, fewest_equal_chunks, leaf_counts
from .cut import Piece, cut_solid
from .normals import plane_offsets, sample_normals
from .overhang_term import OverhangModel
from .plan import Plane
from .sweep import Sweep
from .tree import Tree, TreeNode

__all__ = [
    "SearchBoundError", "InsufficientFleetError", "SearchResult", "Tree", "TreeNode", "beam_search", "chunk_counts",
]

class SearchBoundError(ValueError):
    """The search reached its round, evaluation or (opt-in) time bound without a feasible tree."""


class InsufficientFleetError(ValueError):
    """The fleet carries less material than the mesh needs (the paper's primal condition)."""


@dataclass(frozen=True)
class SearchResult:
    """The best feasible tree, the UAV of each of its leaves, and how the search went."""

    tree: Tree
    assignment: tuple[int, ...]
    rounds: int
    elapsed_s: float
    normals: np.ndarray
    phi_max: float
    target_chunks: int
    cuts_made: int = 0
    leaves_swept: int = 0
    counts_tried: tuple[int, ...] = ()  # the chunk counts the look-ahead aimed at, in order (the last run's first)


@dataclass(frozen=True, eq=False)
class _Candidates:
    """A leaf's ranked-by-sweep cut candidates: normal index, world offset, volume below, cut area."""

    normal: np.ndarray
    offset: np.ndarray
    below: np.ndarray
    area: np.ndarray


@dataclass(eq=False)
class _Context:
    config: SearchConfig
    normals: np.ndarray
    cost: CostModel
    capacities: tuple[float, ...]
    material_factor: float
    concurrency: ConcurrencyModel | None = None
    cache: dict = field(default_factory=dict)
    cuts_made: int = 0
    max_chunk: float | None = None  # largest chunk's material (search.max_chunk_volume_l), m^3; None: the tanks
    deadline: float = math.inf  # time.monotonic() past which the opt-in time bound stops the search
    overhang: OverhangModel | None = None  # the multi-DoF overhang term's model; None when its weight is 0

    @property
    def paper(self) -> bool:
        """Whether this is the paper's search as written (``search.cost: paper``)."""
        return self.config.cost == "paper"

    def exhausted(self) -> bool:
        """Whether the evaluation bound (or the opt-in time bound) is reached."""
        return self.cuts_made >= self.config.max_evaluations or time.monotonic() > self.deadline

    def schedule_term(self, concurrent: int) -> float:
        """The schedule-aware cost term of a tree with ``concurrent`` leaves printable at once."""
        return 0.0 if self.concurrency is None else self.concurrency.term(concurrent)

    def overhang_term(self, overhang_m2: float) -> float:
        """The overhang cost term of a tree whose leaves have ``overhang_m2`` of unsupported overhang."""
        return 0.0 if self.overhang is None else float(self.overhang.term(overhang_m2))

    def overhang_signature(self, overhang_m2: float) -> tuple:
        """What the overhang adds to a tree's identity when symmetric copies are merged (nothing when off)."""
        if self.overhang is None:
            return ()
        return (round(overhang_m2 / (1e-7 * self.overhang.surface)),)

    def candidates(self, piece: Piece, levels: np.ndarray) -> _Candidates:
        key = (piece, tuple(np.round(levels, 15)))
        if key not in self.cache:
            self.cache[key] = _leaf_candidates(piece, self.normals, self.config, levels)
        return self.cache[key]


_PACK_NODE_LIMIT = 200_000  # branch-and-bound nodes per feasibility check: a count, not seconds
_PAIRS_PER_BATCH = 2_000_000  # (triangle, normal) pairs per sweep batch: bounds memory on big meshes


def _leaf_candidates(piece: Piece, normals: np.ndarray, cfg: SearchConfig, levels: np.ndarray) -> _Candidates:
    """Exact sweep over the paper's plane families and (optionally) offsets aimed at volume levels."""
    mesh = piece.solid.to_mesh64()
    verts = np.asarray(mesh.vert_properties, dtype=float)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64)
    per_batch = max(1, _PAIRS_PER_BATCH // max(1, len(faces)))
    parts = [
        _batch_candidates(verts, faces, normals[i:i + per_batch], i, cfg, levels, piece.volume)
        for i in range(0, normals.shape[0], per_batch)
    ]
    return _Candidates(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("normal", "offset", "below", "area")))


def _batch_candidates(verts: np.ndarray, faces: np.ndarray, normals: np.ndarray, first: int, cfg: SearchConfig,
                      levels: np.ndarray, volume: float) -> _Candidates:
    sweep = Sweep.prepare(verts, faces, normals)
    m = normals.shape[0]
    if cfg.cost == "paper":  # every vertex projection (exact duplicates merged), unthinned
        count, tol = sys.maxsize, 0.0
    else:
        count, tol = cfg.offsets_per_normal, cfg.offset_tolerance
    fam = [plane_offsets(verts, n, count, tol) for n in normals]
    width = max(1, max(len(f) for f in fam))
    lo, hi = sweep.height_range()
    world_lo, world_hi = sweep.world_offsets(lo[:, None])[:, 0], sweep.world_offsets(hi[:, None])[:, 0]
    offsets = np.empty((m, width))
    valid = np.zeros((m, width), dtype=bool)
    for i, f in enumerate(fam):
        if len(f):
            offsets[i, : len(f)] = f
            offsets[i, len(f):] = f[-1]
            valid[i, : len(f)] = True
        else:
            offsets[i] = 0.5 * (world_lo[i] + world_hi[i])
    vol, area = sweep.evaluate(offsets)
    rows = np.arange(first, first + m)[:, None]
    normal_idx = [np.broadcast_to(rows, offsets.shape)[valid]]
    off_list, vol_list, area_list = [offsets[valid]], [vol[valid]], [area[valid]]
    if levels.size:
        guess = _aim(offsets, vol, area, valid, world_lo, world_hi, volume, np.sort(levels))
        lv, la = sweep.evaluate(guess)
        normal_idx.append(np.broadcast_to(rows, guess.shape).ravel())
        off_list.append(guess.ravel())
        vol_list.append(lv.ravel())
        area_list.append(la.ravel())
    return _Candidates(
        np.concatenate(normal_idx).astype(np.int64),
        np.concatenate(off_list),
        np.concatenate(vol_list),
        np.concatenate(area_list),
    )


def _aim(offsets: np.ndarray, vol: np.ndarray, area: np.ndarray, valid: np.ndarray, d_lo: np.ndarray,
         d_hi: np.ndarray, total: float, levels: np.ndarray) -> np.ndarray:
    """Offsets (M, L) where the volume below should equal each level: cubic Hermite interpolation of
    the exact sweep between its bracketing samples (V and dV/dd = cut area), then Newton on it."""
    m = offsets.shape[0]
    d = np.concatenate([d_lo[:, None], np.where(valid, offsets, d_hi[:, None]), d_hi[:, None]], axis=1)
    v = np.concatenate([np.zeros((m, 1)), np.where(valid, vol, total), np.full((m, 1), total)], axis=1)
    a = np.concatenate([np.zeros((m, 1)), np.where(valid, area, 0.0), np.zeros((m, 1))], axis=1)
    order = np.argsort(d, axis=1, kind="stable")
    d, v, a = (np.take_along_axis(x, order, axis=1) for x in (d, v, a))
    v = np.maximum.accumulate(v, axis=1)
    lv = np.broadcast_to(levels, (m, levels.size))
    j = np.clip((v[:, None, :] <= lv[:, :, None]).sum(axis=2) - 1, 0, d.shape[1] - 2)
    d0, d1 = np.take_along_axis(d, j, axis=1), np.take_along_axis(d, j + 1, axis=1)
    v0, v1 = np.take_along_axis(v, j, axis=1), np.take_along_axis(v, j + 1, axis=1)
    a0, a1 = np.take_along_axis(a, j, axis=1), np.take_along_axis(a, j + 1, axis=1)
    h = np.maximum(d1 - d0, 1e-15)
    x = np.where(v1 > v0, (lv - v0) / np.maximum(v1 - v0, 1e-300), 0.5).clip(0, 1)
    for _ in range(8):
        x2, x3 = x * x, x * x * x
        f = (2 * x3 - 3 * x2 + 1) * v0 + (x3 - 2 * x2 + x) * h * a0 + (3 * x2 - 2 * x3) * v1 + (x3 - x2) * h * a1 - lv
        df = (6 * x2 - 6 * x) * (v0 - v1) + (3 * x2 - 4 * x + 1) * h * a0 + (3 * x2 - 2 * x) * h * a1
        x = np.where(df > 0, x - f / np.where(df > 0, df, 1.0), x).clip(0, 1)
    return np.sort(d0 + x * h, axis=1)


def _levels(ctx: _Context, piece: Piece) -> np.ndarray:
    """Volumes below worth aiming at: splits of the leaf's k expected chunks into j and k - j, for j
    peeling one chunk off either end or halving, both as j k-ths of the leaf and as j target chunks."""
    if ctx.cost.kind != "lookahead" or not ctx.config.target_offsets:
        return np.zeros(0)
    k = int(leaf_counts(np.array([piece.volume]), ctx.cost.target, ctx.cost.max_piece)[0])
    if k < 2:
        return np.zeros(0)
    j = np.unique([1, k // 2, (k + 1) // 2, k - 1])
    j = j[(j >= 1) & (j < k)]
    lv = np.concatenate([j * piece.volume / k, j * ctx.cost.target, piece.volume - j * ctx.cost.target])
    lv = lv[(lv > 0) & (lv < piece.volume)]
    return np.unique(np.round(lv / piece.volume, 9)) * piece.volume


def _feasible(ctx: _Context, tree: Tree) -> tuple[int, ...] | None:
    material = tree.volumes * ctx.material_factor
    if material.max() > max(ctx.capacities) * (1 + 1e-9):
        return None
    if ctx.max_chunk is not None and material.max() > ctx.max_chunk * (1 + 1e-9):
        return None
    try:
        return pack(material, ctx.capacities, node_limit=_PACK_NODE_LIMIT)
    except BinPackingTimeout:
        return None  # not provably packable within the node bound: not feasible (deterministically)


def _split_leaves(ctx: _Context, tree: Tree) -> list[int]:
    """Which leaves are worth cutting: those the look-ahead expects to become several chunks."""
    if ctx.cost.kind == "lookahead":
        k = leaf_counts(tree.volumes, ctx.cost.target, ctx.cost.max_piece)
        chosen = [i for i in range(len(tree.leaves)) if k[i] >= 2]
        if chosen:
            return chosen
    return list(range(len(tree.leaves)))


@dataclass(frozen=True, eq=False)
class _Proposal:
    """A cut not made yet: its tree, leaf, plane, and the cost the exact sweep predicts for it."""

    tree: Tree
    leaf: int
    normal: np.ndarray
    offset: float
    cost: float
    cut_area: float
    below: float
    overhang: float = 0.0  # the extended tree's predicted least unsupported overhang, m^2 (0: term off)


def _propose(ctx: _Context, tree: Tree) -> Iterator[_Proposal]:
    """Algorithm 2 without cutting: rank every (leaf, normal, offset) of ``tree`` by the exact sweep.

    The sweep gives each candidate's volumes below and above and its cut area, hence the extended
    tree's cost whenever both sides stay connected; they are yielded best first, at most
    ``cuts_per_extension`` distinct ones (candidates with the same volumes and cut area, e.g.
    rotated copies on a symmetric mesh, count once).
    """
    cfg = ctx.config
    vols = tree.volumes
    rows = []
    for li in _split_leaves(ctx, tree):
        path, piece = tree.leaves[li]
        cand = ctx.candidates(piece, _levels(ctx, piece))
        below = cand.below
        above = piece.volume - below
        floor = max(cfg.min_piece_volume, 1e-6 * piece.volume)
        ok = (below >= floor) & (above >= floor)
        if not ok.any():
            continue
        others = np.delete(vols, li)
        area = tree.cut_area + cand.area[ok]
        # one cut raises the leaves printable at once by at most one (its two sides touch)
        score = ctx.cost.score_split(others, below[ok], above[ok], area) + ctx.schedule_term(tree.concurrent + 1)
        over = np.zeros(score.shape)
        if ctx.overhang is not None:
            side_below, side_above = ctx.overhang.split(piece, cand.normal, cand.offset)
            over = tree.overhang - ctx.overhang.value(piece) + side_below[ok] + side_above[ok]
            score = score + ctx.overhang.term(over)
        rows.append((li, np.nonzero(ok)[0], score, below[ok], area, cand, over))
    if not rows:
        return
    leaf = np.concatenate([np.full(r[1].size, r[0]) for r in rows])
    which = np.concatenate([np.full(r[1].size, k) for k, r in enumerate(rows)])
    cidx = np.concatenate([r[1] for r in rows])
    score = np.concatenate([r[2] for r in rows])
    below = np.concatenate([r[3] for r in rows])
    area = np.concatenate([r[4] for r in rows])
    over = np.concatenate([r[6] for r in rows])
    order = np.lexsort((cidx, leaf, area, np.floor(score / max(cfg.tie_tolerance, 1e-15))))
    seen: set = set()
    vscale = 1e-7 * float(vols.sum())
    spatial = ctx.concurrency is not None  # where a cut lies matters: rotated copies are not the same
    for o in order:
        cand = rows[which[o]][5]
        if not ctx.paper:  # the paper's search neither merges symmetric copies nor caps the cuts per tree
            key = (int(leaf[o]), round(float(below[o]) / vscale), round(float(area[o]) / 1e-6))
            if spatial:
                key += (int(cand.normal[cidx[o]]),)
            key += ctx.overhang_signature(float(over[o]))
            if key in seen:
                continue
            seen.add(key)
        yield _Proposal(tree, int(leaf[o]), ctx.normals[cand.normal[cidx[o]]], float(cand.offset[cidx[o]]),
                        float(score[o]), float(area[o]), float(below[o]), float(over[o]))
        if not ctx.paper and len(seen) >= cfg.cuts_per_extension:
            return


def _materialise(ctx: _Context, prop: _Proposal) -> Tree | None:
    """Make the proposed cut with manifold3d; the new tree shares every other subtree with its parent."""
    tree = prop.tree
    path, piece = tree.leaves[prop.leaf]
    res = cut_solid(piece.solid, prop.normal, prop.offset, ctx.config.min_piece_volume, piece.area)
    ctx.cuts_made += 1
    if not res.ok:
        return None
    n = prop.normal
    plane = Plane(tuple(map(float, n)), tuple(map(float, prop.offset * n)))
    node = TreeNode(
        plane,
        tuple(TreeNode(piece=p) for p in res.negative),
        tuple(TreeNode(piece=p) for p in res.positive),
    )
    li = prop.leaf
    new_leaves = (
        tree.leaves[:li]
        + tuple((path + ((0, j),), p) for j, p in enumerate(res.negative))
        + tuple((path + ((1, j),), p) for j, p in enumerate(res.positive))
        + tree.leaves[li + 1:]
    )
    cut_area = tree.cut_area + res.cut_area
    concurrent = ctx.concurrency.concurrent([p for _, p in new_leaves]) if ctx.concurrency is not None else 0
    cost = ctx.cost.score([p.volume for _, p in new_leaves], cut_area) + ctx.schedule_term(concurrent)
    overhang = 0.0
    if ctx.overhang is not None:
        bounds = ctx.overhang.bounds(piece)
        unit = tuple(map(float, n / np.linalg.norm(n)))
        offset = float(prop.offset / np.linalg.norm(n))
        for side, pieces in ((-1, res.negative), (1, res.positive)):
            for p in pieces:
                ctx.overhang.register(p, bounds + ((unit, offset, side),))
        overhang = ctx.overhang.total([p for _, p in new_leaves])
        cost += ctx.overhang_term(overhang)
    return Tree(tree.root.replaced(path, node), new_leaves, cut_area, cost, tree.cuts + 1, concurrent, overhang)


def _next_beam(ctx: _Context, beam: list[Tree]) -> list[Tree]:
    """One round of Algorithm 1, evaluated lazily: the ``w_outer`` best extensions, at most ``w_inner``
    per tree. Proposals are taken best-first by predicted cost and only then cut; a cut whose sides
    fall apart into several pieces gets its true cost and goes back into the queue, so trees that
    would be dropped are never cut."""
    cfg = ctx.config
    tie = max(cfg.tie_tolerance, 1e-15)
    scale = 1e-9 * ctx.cost.total_volume
    heap: list = []
    seq = 0
    streams: dict[int, Iterator[_Proposal]] = {}

    def feed(tree: Tree) -> None:
        # Each tree has one proposal in the queue at a time: its next best, pushed when the last is taken.
        nonlocal seq
        prop = next(streams[id(tree)], None)
        if prop is not None:
            heapq.heappush(heap, (math.floor(prop.cost / tie), prop.cut_area, seq, prop))
            seq += 1

    for tree in beam:
        streams[id(tree)] = _propose(ctx, tree)
        feed(tree)
        if time.monotonic() > ctx.deadline:
            break
    kept: list[Tree] = []
    per_parent: dict[int, int] = {}
    seen: set = set()
    while heap and len(kept) < cfg.w_outer:
        _, _, _, item = heapq.heappop(heap)
        if isinstance(item, _Proposal):
            if per_parent.get(id(item.tree), 0) >= cfg.w_inner:
                continue
            feed(item.tree)
            vols = np.delete(item.tree.volumes, item.leaf)
            predicted = np.concatenate([vols, [item.below, item.tree.leaves[item.leaf][1].volume - item.below]])
            if (ctx.concurrency is None and not ctx.paper
                    and tuple(sorted(np.round(predicted / scale).astype(np.int64).tolist()))
                    + ctx.overhang_signature(item.overhang) in seen):
                continue  # the same volumes as a tree already kept (a symmetric copy): not worth a cut
            if ctx.exhausted():
                break  # the evaluation bound: no more cuts this search
            new = _materialise(ctx, item)
            if new is None:
                continue
            heapq.heappush(heap, (math.floor(new.cost / tie), new.cut_area, seq, (item.tree, new)))
            seq += 1
            continue
        parent, new = item
        if per_parent.get(id(parent), 0) >= cfg.w_inner:
            continue
        if not ctx.paper:  # the paper keeps the W_outer best, copies included
            sig = (_signature(new, scale) + ((new.concurrent,) if ctx.concurrency is not None else ())
                   + ctx.overhang_signature(new.overhang))
            if sig in seen:
                continue
            seen.add(sig)
        per_parent[id(parent)] = per_parent.get(id(parent), 0) + 1
        kept.append(new)
    return kept


def _signature(tree: Tree, scale: float) -> tuple:
    return tuple(sorted(np.round(tree.volumes / scale).astype(np.int64).tolist()))


def _concurrency_model(solid: manifold3d.Manifold, config: SearchConfig, k_target: int,
                       separation: float | None) -> ConcurrencyModel | None:
    """The schedule-aware term's model, or None when its weight is 0."""
    if config.weight_concurrency <= 0.0:
        return None
    distance = config.separation_m if config.separation_m > 0 else separation
    if distance is None or not distance > 0:
        raise ValueError(
            f"search.weight_concurrency={config.weight_concurrency:g} needs a separation distance > 0 m:"
            f" set search.separation_m or pass separation, got {distance!r}"
        )
    ground_z = float(solid.bounding_box()[2])
    return ConcurrencyModel(config.weight_concurrency, float(distance), k_target, ground_z, config.concurrency_scope)


def chunk_counts(material: float, capacities: tuple[float, ...], first: int, extra: int,
                 max_chunk: float | None = None, limit: int = 100000) -> tuple[int, ...]:
    """``first`` and the next ``extra`` chunk counts k whose k equal chunks (material / k each, at most
    ``max_chunk``) the fleet's tanks can carry: the counts the look-ahead may aim at."""
    caps = np.asarray(capacities, dtype=float)
    out = [first]
    k = first
    while len(out) <= extra and k < min(limit, first + 64 * (extra + 1)):
        k += 1
        size = material / k
        if max_chunk is not None and size > max_chunk * (1 + 1e-9):
            continue
        if np.floor(caps / size * (1 + 1e-9)).sum() >= k:
            out.append(k)
    return tuple(out)


def _final_score(ctx: _Context, tree: Tree) -> float:
    """How finished trees of different chunk counts compare: plain CV plus the weighted terms."""
    cfg = ctx.config
    return (coefficient_of_variation(tree.volumes) + cfg.weight_chunks * len(tree.leaves)
            + cfg.weight_cut_area * tree.cut_area + ctx.schedule_term(tree.concurrent)
            + ctx.overhang_term(tree.overhang))


def _balanced(ctx: _Context, solid: manifold3d.Manifold, result: SearchResult) -> SearchResult:
    """The finished tree with its cuts slid along their normals for equal chunks (see
    :mod:`aerial_print_env.geometry.balance`), when its CV is above ``count_cv_goal`` and the
    balanced tree is feasible and scores better; otherwise ``result`` unchanged. The pass evens
    volumes only, so with the overhang or concurrency term on (whose trade-off against CV the search
    made) it is skipped."""
    cfg, tree = ctx.config, result.tree
    if (ctx.cost.kind != "lookahead" or ctx.paper or cfg.balance_iterations == 0 or len(tree.leaves) < 2
            or ctx.overhang is not None or ctx.concurrency is not None
            or coefficient_of_variation(tree.volumes) <= cfg.count_cv_goal):
        return result
    root_piece = tree.leaves[0][1] if tree.root.piece is not None else Piece.of(solid)
    balanced = balance_tree(tree, root_piece, cfg.min_piece_volume, cfg.balance_iterations)
    if balanced is None:
        return result
    ctx.cuts_made += balanced.cuts_made
    cost = ctx.cost.score([p.volume for _, p in balanced.leaves], balanced.cut_area)
    new = Tree(balanced.root, balanced.leaves, balanced.cut_area, cost, tree.cuts)
    assign = _feasible(ctx, new)
    if assign is None or _final_score(ctx, new) >= _final_score(ctx, tree) - max(cfg.tie_tolerance, 1e-15):
        return result
    return replace(result, tree=new, assignment=assign)


def beam_search(
    solid: manifold3d.Manifold,
    fleet: FleetConfig,
    config: SearchConfig,
    *,
    on_round: Callable[[int, Tree], None] | None = None,
    separation: float | None = None,
    slicer: SlicerConfig | None = None,
) -> SearchResult:
    """Algorithm 1: the best feasible BSP tree of ``solid`` for ``fleet``, or :class:`SearchBoundError`.

    With the look-ahead cost the search aims at K chunks, then (while no finished tree reaches
    ``config.count_cv_goal``) at the next counts the tanks allow, and keeps the best finished tree
    (see the module docstring). ``separation`` (m) is the distance D the schedule-aware term uses when
    ``config.weight_concurrency`` is positive (``config.separation_m`` when that is set). ``slicer``
    gives the overhang term (``config.weight_overhang`` > 0) its overhang limit and auto-mode cones
    (default: :class:`SlicerConfig`'s).
    """
    start = time.monotonic()
    volume = float(solid.volume())
    capacities = fleet.capacities_m3
    material = volume * config.material_factor
    if material > sum(capacities) * (1 + 1e-9):
        raise InsufficientFleetError(
            f"the fleet carries {sum(capacities) / 1e-3:.4g} L in total but the mesh needs"
            f" {material / 1e-3:.4g} L of material ({volume / 1e-3:.4g} L x material_factor"
            f" {config.material_factor:g}); add UAVs or capacity"
        )
    phi_max = config.phi_max(fleet.extruder.phi_extr)
    phase = 0.0 if config.seed == 0 else float(np.random.default_rng(config.seed).uniform(0, 2 * math.pi))
    normals = sample_normals(config.n_normals, phi_max, phase)
    max_chunk = config.max_chunk_material_m3
    k_fewest = fewest_equal_chunks(material, capacities, max_chunk=max_chunk)
    extra = config.extra_chunk_counts if config.cost == "lookahead" else 0
    counts = chunk_counts(material, capacities, k_fewest, extra, max_chunk)
    deadline = start + config.time_limit_s if config.time_limit_s > 0 else math.inf
    cache: dict = {}
    overhang = _overhang_model(solid, config, normals, phi_max, slicer)
    best: tuple[float, SearchResult] | None = None
    failure: SearchBoundError | None = None
    tried: list[int] = []
    cuts = 0
    for k in counts:
        tried.append(k)
        ctx = _context(solid, config, normals, capacities, k, max_chunk, separation, cache, deadline, overhang)
        try:
            result = _search_count(ctx, solid, k, start, phi_max, on_round)
        except SearchBoundError as exc:
            failure = failure or exc
            cuts += ctx.cuts_made
            if time.monotonic() > deadline:
                break
            continue
        result = _balanced(ctx, solid, result)
        cuts += ctx.cuts_made
        score = _final_score(ctx, result.tree)
        if best is None or score < best[0] - max(config.tie_tolerance, 1e-15):
            best = (score, result)
        chosen = best[1]
        if (len(chosen.tree.leaves) <= chosen.target_chunks
                or coefficient_of_variation(chosen.tree.volumes) <= config.count_cv_goal
                or time.monotonic() > deadline):
            break  # no extra, unequal chunk to get rid of
    if best is None:
        assert failure is not None
        if len(tried) > 1:
            raise SearchBoundError(f"{failure} (aimed at {', '.join(map(str, tried))} chunks)")
        raise failure
    return replace(best[1], elapsed_s=time.monotonic() - start, cuts_made=cuts, leaves_swept=len(cache),
                   counts_tried=tuple(tried))


def _context(solid: manifold3d.Manifold, config: SearchConfig, normals: np.ndarray, capacities: tuple[float, ...],
             k_target: int, max_chunk: float | None, separation: float | None, cache: dict,
             deadline: float, overhang: OverhangModel | None = None) -> _Context:
    """The search state's shared part for one chunk count: the cost aimed at ``k_target`` chunks."""
    volume = float(solid.volume())
    max_piece = min(max(capacities), max_chunk or math.inf) / config.material_factor
    kind = "cv" if config.cost == "paper" else config.cost
    cost = CostModel(kind, volume, volume / k_target, max_piece, config.weight_chunks, config.weight_cut_area)
    concurrency = _concurrency_model(solid, config, k_target, separation)
    return _Context(config, normals, cost, capacities, config.material_factor, concurrency, cache,
                    max_chunk=max_chunk, deadline=deadline, overhang=overhang)


def _overhang_model(solid: manifold3d.Manifold, config: SearchConfig, normals: np.ndarray, phi_max: float,
                    slicer: SlicerConfig | None) -> OverhangModel | None:
    """The overhang term's model with the slicer's auto-mode candidates, or None when its weight is 0."""
    if config.weight_overhang <= 0.0:
        return None
    slicer = slicer if slicer is not None else SlicerConfig()
    tilt = math.radians(slicer.auto_max_tilt_deg) if slicer.auto_max_tilt_deg > 0 else phi_max
    return OverhangModel.of(solid, config.weight_overhang, normals, slicer.overhang_limit_deg, tilt,
                            slicer.auto_cone_directions, slicer.auto_cone_rings)


def _search_count(ctx: _Context, solid: manifold3d.Manifold, k_target: int, start: float, phi_max: float,
                  on_round: Callable[[int, Tree], None] | None) -> SearchResult:
    """Algorithm 1 aimed at ``k_target`` chunks: its best feasible tree, or :class:`SearchBoundError`."""
    config, cost, concurrency = ctx.config, ctx.cost, ctx.concurrency
    volume = cost.total_volume
    root_piece = Piece.of(solid)
    root_count = concurrency.concurrent([root_piece]) if concurrency is not None else 0
    root_over = 0.0
    if ctx.overhang is not None:
        ctx.overhang.register(root_piece, ())
        root_over = ctx.overhang.value(root_piece)
    root = Tree(TreeNode(piece=root_piece), (((), root_piece),), 0.0,
                cost.score([volume], 0.0) + ctx.schedule_term(root_count) + ctx.overhang_term(root_over), 0,
                root_count, root_over)
    assign = _feasible(ctx, root)
    if assign is not None:
        return SearchResult(root, assign, 0, time.monotonic() - start, ctx.normals, phi_max, k_target, 0, 0)
    beam = [root]
    best_open = root
    best_feasible: tuple[Tree, tuple[int, ...]] | None = None
    rounds = 0
    stop_reason = ""
    while True:
        if rounds >= config.max_rounds:
            stop_reason = f"the round bound max_rounds={config.max_rounds}"
            break
        if ctx.cuts_made >= config.max_evaluations:
            stop_reason = f"the evaluation bound max_evaluations={config.max_evaluations}"
            break
        if time.monotonic() > ctx.deadline:
            stop_reason = f"the opt-in time bound time_limit_s={config.time_limit_s:g}"
            break
        rounds += 1
        kept = _next_beam(ctx, beam)
        beam = []
        for t in kept:
            a = _feasible(ctx, t)
            if a is not None:
                if best_feasible is None or t.cost < best_feasible[0].cost:
                    best_feasible = (t, a)
            else:
                beam.append(t)
        if beam:
            best_open = beam[0]
        if on_round is not None:
            on_round(rounds, best_feasible[0] if best_feasible else (beam[0] if beam else best_open))
        if ctx.paper:
            if best_feasible is not None and not beam:
                break  # the paper's rule: every tree of the beam is feasible
        elif best_feasible is not None and (not beam or best_feasible[0].cost <= beam[0].cost):
            break
        if not beam:  # a round the time bound cut short may leave nothing to extend: name the bound then
            stop_reason = (f"the opt-in time bound time_limit_s={config.time_limit_s:g}"
                           if time.monotonic() > ctx.deadline else "no tree could be extended further")
            break
    if best_feasible is None:
        best = best_open
        raise SearchBoundError(
            f"the chunker reached {stop_reason} after {rounds} rounds, {ctx.cuts_made} cuts and"
            f" {time.monotonic() - start:.1f} s without a feasible tree; best tree found: {best.describe()}"
            f"; the largest UAV carries {max(ctx.capacities) / 1e-3:.4g} L"
            + (f", chunks may hold at most {ctx.max_chunk / 1e-3:.4g} L" if ctx.max_chunk is not None else "")
        )
    tree, assign = best_feasible
    return SearchResult(tree, assign, rounds, time.monotonic() - start, ctx.normals, phi_max, k_target,
                        ctx.cuts_made, len(ctx.cache))
