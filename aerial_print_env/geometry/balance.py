"""Balancing a finished BSP tree: every cut plane slid along its own normal so that each side holds
its share of the chunks below it.

The beam search picks cut offsets from a finite family (thinned vertex projections and offsets aimed
at target volumes, computed for the leaf as it was when the cut was made), so a tree whose cuts
leave a side in several pieces can end with chunks of unequal volume although every cut could be
moved to even them out. This pass rebuilds the tree top-down with the same normals and the same
shape: at each cut the offset is solved so that the volume below is (chunks below / chunks in the
subtree) of the node's piece, by safeguarded Newton on the exact volume below (along a unit normal
its derivative is the cut area), keeping only offsets that leave as many connected pieces on each
side as the cut had; each side's subtrees go to the new pieces nearest the ones they held. Since
the normals do not change every cut keeps its slope within phi_max, and every leaf is still one
connected piece. The work is bounded by a count of cuts per plane, not by time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .cut import CutResult, Piece, cut_solid
from .plan import Plane
from .tree import Path, Tree, TreeNode

__all__ = ["Balanced", "balance_tree"]

_REL_TOL = 1e-9  # a cut is solved when its volume below is within this share of its piece's volume


@dataclass(frozen=True)
class Balanced:
    """The rebuilt tree: root, leaves in print order with their paths, total cut area, cuts made."""

    root: TreeNode
    leaves: tuple[tuple[Path, Piece], ...]
    cut_area: float
    cuts_made: int


class _ShapeChanged(Exception):
    """No offset tried kept a cut's count of connected pieces on each side."""


def balance_tree(tree: Tree, root_piece: Piece, min_piece_volume: float, iterations: int) -> Balanced | None:
    """``tree`` (whose root holds ``root_piece``) with every cut re-solved for equal chunks, or None
    when some cut could not keep its shape; at most ``iterations`` cuts per plane."""
    if iterations < 1:
        raise ValueError(f"balancing needs at least 1 cut per plane, got iterations={iterations!r}")
    state = _State(min_piece_volume, iterations)
    try:
        root = state.rebuild(tree.root, root_piece, ())
    except _ShapeChanged:
        return None
    return Balanced(root, tuple(state.leaves), state.cut_area, state.cuts)


def _leaf_count(node: TreeNode) -> int:
    if node.piece is not None:
        return 1
    return sum(_leaf_count(c) for c in node.negative + node.positive)


def _box(node: TreeNode) -> np.ndarray:
    """The bounding box (min xyz, max xyz) of a subtree's leaves: where the piece it holds lies."""
    if node.piece is not None:
        return np.asarray(node.piece.solid.bounding_box(), dtype=float)
    boxes = np.array([_box(c) for c in node.negative + node.positive])
    return np.concatenate([boxes[:, :3].min(axis=0), boxes[:, 3:].max(axis=0)])


def _centre(box: np.ndarray) -> np.ndarray:
    return 0.5 * (box[:3] + box[3:])


def _match(subtrees: tuple[TreeNode, ...], pieces: tuple[Piece, ...]) -> list[Piece]:
    """The new piece for each subtree: pairs taken nearest (bounding-box centres) first."""
    if len(subtrees) == 1:
        return [pieces[0]]
    old = np.array([_centre(_box(s)) for s in subtrees])
    new = np.array([_centre(np.asarray(p.solid.bounding_box(), dtype=float)) for p in pieces])
    dist = np.linalg.norm(old[:, None, :] - new[None, :, :], axis=2)
    out: list[Piece | None] = [None] * len(subtrees)
    for flat in np.argsort(dist, axis=None, kind="stable"):
        i, j = divmod(int(flat), len(pieces))
        if out[i] is None and all(pieces[j] is not p for p in out):
            out[i] = pieces[j]
    return out  # type: ignore[return-value]


@dataclass
class _State:
    min_piece_volume: float
    iterations: int
    cuts: int = 0
    cut_area: float = 0.0
    leaves: list = field(default_factory=list)

    def rebuild(self, node: TreeNode, piece: Piece, path: Path) -> TreeNode:
        """The subtree ``node`` rebuilt on ``piece`` (its leaves appended in print order)."""
        if node.piece is not None:
            self.leaves.append((path, piece))
            return TreeNode(piece=piece)
        assert node.plane is not None
        length = float(np.linalg.norm(node.plane.n))
        n = node.plane.n / length
        below = sum(_leaf_count(c) for c in node.negative)
        want = piece.volume * below / _leaf_count(node)
        offset, cut = self._solve(piece, n, node.plane.offset / length, want, len(node.negative), len(node.positive))
        self.cut_area += cut.cut_area
        sides = []
        for side, subtrees, pieces in ((0, node.negative, cut.negative), (1, node.positive, cut.positive)):
            sides.append(tuple(
                self.rebuild(sub, p, path + ((side, j),))
                for j, (sub, p) in enumerate(zip(subtrees, _match(subtrees, pieces)))
            ))
        plane = Plane(tuple(map(float, node.plane.normal)), tuple(map(float, offset * n)))
        return TreeNode(plane, sides[0], sides[1])

    def _solve(self, piece: Piece, n: np.ndarray, start: float, want: float, n_neg: int,
               n_pos: int) -> tuple[float, CutResult]:
        """The offset along ``n`` whose cut leaves ``want`` m^3 below in ``n_neg`` pieces (``n_pos``
        above), nearest ``want`` among at most ``iterations`` tries from ``start``: Newton steps on the
        volume below, kept inside its bracket, and bisection back towards the best offset so far when
        a try changes the pieces (the target may lie where the shape cannot be kept)."""
        mesh = piece.solid.to_mesh64()
        proj = np.asarray(mesh.vert_properties, dtype=float)[:, :3] @ n
        lo, hi = float(proj.min()), float(proj.max())
        best: tuple[float, float, CutResult] | None = None
        d = min(max(start, lo), hi)
        for _ in range(self.iterations):
            cut = cut_solid(piece.solid, n, d, self.min_piece_volume, piece.area)
            self.cuts += 1
            vol = sum(p.volume for p in cut.negative)
            kept = cut.ok and len(cut.negative) == n_neg and len(cut.positive) == n_pos
            if kept and (best is None or abs(vol - want) < best[0]):
                best = (abs(vol - want), d, cut)
            if kept and abs(vol - want) <= _REL_TOL * piece.volume:
                break
            if not kept and best is not None:
                if d < best[1]:
                    lo = max(lo, d)
                else:
                    hi = min(hi, d)
                d = 0.5 * (d + best[1])
                continue
            if vol < want:
                lo = max(lo, d)
            else:
                hi = min(hi, d)
            step = d + (want - vol) / cut.cut_area if cut.cut_area > 0 else np.nan
            d = float(step) if lo < step < hi else 0.5 * (lo + hi)
        if best is None:
            raise _ShapeChanged
        return best[1], best[2]
