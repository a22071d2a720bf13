"""The beam search's persistent BSP trees: nodes holding a cut plane or a leaf piece, and a search state."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cut import Piece
from .plan import Plane

__all__ = ["Path", "Tree", "TreeNode"]

Path = tuple[tuple[int, int], ...]  # (side: 0 negative / 1 positive, index among that side's pieces)


@dataclass(frozen=True, eq=False)
class TreeNode:
    """A persistent BSP node: a cut plane with its two sides' subtrees, or a leaf holding a piece."""

    plane: Plane | None = None
    negative: tuple["TreeNode", ...] = ()
    positive: tuple["TreeNode", ...] = ()
    piece: Piece | None = None

    def replaced(self, path: Path, subtree: "TreeNode") -> "TreeNode":
        """This tree with the node at ``path`` replaced by ``subtree`` (path copying)."""
        if not path:
            return subtree
        (side, index), rest = path[0], path[1:]
        children = list(self.positive if side else self.negative)
        children[index] = children[index].replaced(rest, subtree)
        if side:
            return TreeNode(self.plane, self.negative, tuple(children))
        return TreeNode(self.plane, tuple(children), self.positive)


@dataclass(frozen=True, eq=False)
class Tree:
    """A search state: the root, its leaves in print order (with paths), the cuts' total area, its cost."""

    root: TreeNode
    leaves: tuple[tuple[Path, Piece], ...]
    cut_area: float
    cost: float
    cuts: int = 0
    concurrent: int = 0  # leaves printable at once (the concurrency term's count; 0 when it is off)
    overhang: float = 0.0  # the leaves' least unsupported overhang, m^2 (the overhang term's; 0 when it is off)

    @property
    def volumes(self) -> np.ndarray:
        return np.array([p.volume for _, p in self.leaves])

    def describe(self) -> str:
        vols = ", ".join(f"{v / 1e-3:.3f}" for v in sorted(self.volumes, reverse=True))
        return f"{len(self.leaves)} chunks after {self.cuts} cuts, cost {self.cost:.4g}, volumes [{vols}] L"
