"""The chunker's product: planes, the BSP tree, and the chunks in print order.

These are plain frozen values that cross the boundary to planning, slicing and simulation; a
plan is written as ``plan.json`` plus one STL per chunk and read back into the same objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator

import numpy as np
import trimesh


@dataclass(frozen=True)
class Plane:
    """The plane {x : n . (x - p) = 0}; the positive side is where n . (x - p) > 0."""

    normal: tuple[float, float, float]
    point: tuple[float, float, float]

    @property
    def n(self) -> np.ndarray:
        return np.asarray(self.normal, dtype=float)

    @property
    def p(self) -> np.ndarray:
        return np.asarray(self.point, dtype=float)

    @property
    def offset(self) -> float:
        """d in n . x = d."""
        return float(self.n @ self.p)

    def signed_distance(self, x: np.ndarray) -> np.ndarray:
        """n . (x - p) for points ``x`` of shape (..., 3)."""
        return (np.asarray(x, dtype=float) - self.p) @ self.n

    def to_json(self) -> dict:
        return {"normal": list(map(float, self.normal)), "point": list(map(float, self.point))}

    @classmethod
    def from_json(cls, d: dict) -> "Plane":
        return cls(tuple(map(float, d["normal"])), tuple(map(float, d["point"])))  # type: ignore[arg-type]


GROUND = Plane((0.0, 0.0, 1.0), (0.0, 0.0, 0.0))


@dataclass(frozen=True)
class BSPNode:
    """A node of the BSP tree: an inner node holds a cut plane, a leaf holds one chunk id.

    A cut may leave a side in several connected pieces, so each side is a tuple of subtrees
    (negative side = left, positive side = right); a leaf has ``plane is None``.
    """

    plane: Plane | None = None
    negative: tuple["BSPNode", ...] = ()
    positive: tuple["BSPNode", ...] = ()
    chunk_id: int | None = None

    @property
    def is_leaf(self) -> bool:
        return self.plane is None

    def leaves_in_order(self) -> Iterator["BSPNode"]:
        """In-order traversal of the leaves, negative side first: the paper's print priority."""
        if self.is_leaf:
            yield self
            return
        for child in self.negative:
            yield from child.leaves_in_order()
        for child in self.positive:
            yield from child.leaves_in_order()

    def planes(self) -> Iterator[Plane]:
        """Every cut plane of the subtree (pre-order)."""
        if self.plane is not None:
            yield self.plane
        for child in (*self.negative, *self.positive):
            yield from child.planes()


@dataclass(frozen=True, eq=False)
class Chunk:
    """One printable piece: a closed mesh, its volume, where it sits in the print, and its base.

    ``bounds`` are the cuts of the root-to-leaf path with the side the chunk lies on
    (-1 negative, +1 positive); ``base_plane`` is the cut it rests on (``None``: the ground).
    """

    id: int
    mesh: trimesh.Trimesh
    volume_m3: float
    order: int
    uav: int = -1
    base_plane: Plane | None = None
    bounds: tuple[tuple[Plane, int], ...] = field(default=())
    on_ground: bool = False  # also touches the ground (a chunk above a tilted cut can reach z = 0 too)


@dataclass(frozen=True, eq=False)
class ChunkPlan:
    """A decomposition of a mesh into chunks, in print order, with its tree and scores."""

    chunks: tuple[Chunk, ...]
    tree: BSPNode
    feasible: bool
    cost: float
    cv: float
    mesh_volume_m3: float
    capacities_m3: tuple[float, ...]
    phi_max: float
    seed: int = 0

    def chunk(self, chunk_id: int) -> Chunk:
        for c in self.chunks:
            if c.id == chunk_id:
                return c
        raise KeyError(f"no chunk with id {chunk_id} in the plan (ids: {[c.id for c in self.chunks]})")

    @property
    def volumes_m3(self) -> np.ndarray:
        return np.array([c.volume_m3 for c in self.chunks])
