"""The chunker's schedule-aware term: how many chunks of a tree could be printed at the same time.

Two UAVs may print at once only when their chunks' footprints (the chunks projected on the
ground) are at least the separation distance D apart (see ``geometry.separation``). A plan whose
chunks are long horizontal rings or stacked slabs leaves every pair in conflict, so the fleet
prints one chunk at a time whatever the scheduler does. This term counts the leaves that can
print together: the size of an independent set of the leaves' conflict graph (footprints closer
than D), optionally among the leaves that stand on the ground only, the first wave of a schedule.

Footprints are the convex hulls of the leaves' vertices projected on the ground: a cheap superset
of the true footprint, so the distances are never overestimated and a pair counted as
concurrent is concurrent for the scheduler too. The independent set is the min-degree greedy one
(deterministic: ties go to the leaf that comes first in print order), a lower bound of the largest.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from .cut import Piece

__all__ = ["ConcurrencyModel", "greedy_independent_set"]

SCOPES = ("all", "ground")


def greedy_independent_set(conflict: np.ndarray) -> list[int]:
    """Indices of an independent set of the symmetric boolean conflict matrix (min-degree greedy)."""
    conflict = np.asarray(conflict, dtype=bool)
    alive = np.ones(len(conflict), dtype=bool)
    chosen: list[int] = []
    while alive.any():
        degree = np.where(alive, (conflict & alive[None, :]).sum(axis=1), np.iinfo(np.int64).max)
        i = int(np.argmin(degree))
        chosen.append(i)
        alive &= ~conflict[i]
        alive[i] = False
    return chosen


@dataclass(eq=False)
class ConcurrencyModel:
    """Scores a tree's leaves by how many of them can print at once, D apart (m), ``target`` chunks expected.

    ``weight * (1 - concurrent / target)``, at least 0; ``scope`` 'all' counts every leaf,
    'ground' only those reaching the ground plane ``ground_z``.
    """

    weight: float
    separation: float
    target: int
    ground_z: float = 0.0
    scope: str = "all"
    _hulls: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if self.scope not in SCOPES:
            raise ValueError(f"concurrency scope must be one of {list(SCOPES)}, got {self.scope!r}")
        if not self.separation > 0:
            raise ValueError(f"the separation distance must be > 0 m, got {self.separation!r}")
        if self.target < 1:
            raise ValueError(f"the expected number of chunks must be >= 1, got {self.target!r}")

    @property
    def active(self) -> bool:
        return self.weight > 0.0

    def _footprint(self, piece: Piece) -> tuple[BaseGeometry, bool]:
        """The piece's convex footprint and whether it reaches the ground (cached per piece)."""
        key = id(piece)
        if key not in self._hulls:
            verts = np.asarray(piece.solid.to_mesh().vert_properties, dtype=float)[:, :3]
            hull = shapely.MultiPoint(verts[:, :2]).convex_hull
            self._hulls[key] = (piece, hull, bool(verts[:, 2].min() <= self.ground_z + 1e-6))
        _, hull, ground = self._hulls[key]
        return hull, ground

    def concurrent(self, pieces: list[Piece] | tuple[Piece, ...]) -> int:
        """How many of ``pieces`` can be printed at the same time (an independent set of their conflicts)."""
        feet = [self._footprint(p) for p in pieces]
        if self.scope == "ground":
            feet = [f for f in feet if f[1]]
        if not feet:
            return 0
        hulls = np.array([h for h, _ in feet], dtype=object)
        dist = shapely.distance(hulls[:, None], hulls[None, :])
        conflict = dist < self.separation
        np.fill_diagonal(conflict, False)
        return len(greedy_independent_set(conflict))

    def term(self, concurrent: int) -> float:
        """The cost term of a tree with ``concurrent`` leaves printable at once."""
        if not self.active:
            return 0.0
        return self.weight * max(0.0, 1.0 - concurrent / self.target)
