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


@dataclass(frozen=True)
class DirectionScore:
    """One candidate build direction of a chunk and what printing along it costs.

    ``overhang_m2``: area of the chunk's surface that overhangs the layers beyond the overhang limit
    and rests on nothing (m^2); ``staircase_m``: the area-weighted mean cusp height h |n . d| of the
    rest of its free surface (m); see :mod:`aerial_print_env.geometry.overhang`.
    """

    name: str
    direction: tuple[float, float, float]
    overhang_m2: float
    staircase_m: float

    @property
    def tilt_deg(self) -> float:
        """Angle of the direction to +z, degrees."""
        return float(np.degrees(np.arccos(np.clip(self.direction[2], -1.0, 1.0))))

    def to_json(self) -> dict:
        return {"name": self.name, "direction": [float(x) for x in self.direction],
                "overhang_m2": float(self.overhang_m2), "staircase_m": float(self.staircase_m)}

    @classmethod
    def from_json(cls, d: dict) -> "DirectionScore":
        return cls(str(d["name"]), tuple(map(float, d["direction"])),  # type: ignore[arg-type]
                   float(d["overhang_m2"]), float(d["staircase_m"]))


@dataclass(frozen=True)
class BuildChoice:
    """The build direction a slicer mode gives a chunk, and the figures it was chosen on.

    ``mode`` is the slicer mode (planar, base-parallel, auto); ``chosen`` the direction sliced
    along; ``candidates`` every direction scored (for a fixed mode: planar and base-parallel, for
    comparison). ``surface_m2`` is the chunk's whole surface, ``supported_m2`` the part of it that
    rests on the ground, the base cut or chunks printed before it.
    """

    mode: str
    overhang_limit_deg: float
    layer_height: float
    chosen: DirectionScore
    candidates: tuple[DirectionScore, ...]
    surface_m2: float
    supported_m2: float

    def candidate(self, name: str) -> DirectionScore:
        for c in self.candidates:
            if c.name == name:
                return c
        raise KeyError(f"no candidate {name!r} (have {[c.name for c in self.candidates]})")

    def to_json(self) -> dict:
        return {"mode": self.mode, "overhang_limit_deg": float(self.overhang_limit_deg),
                "layer_height_m": float(self.layer_height), "chosen": self.chosen.to_json(),
                "candidates": [c.to_json() for c in self.candidates], "surface_m2": float(self.surface_m2),
                "supported_m2": float(self.supported_m2)}

    @classmethod
    def from_json(cls, d: dict) -> "BuildChoice":
        return cls(str(d["mode"]), float(d["overhang_limit_deg"]), float(d["layer_height_m"]),
                   DirectionScore.from_json(d["chosen"]), tuple(DirectionScore.from_json(c) for c in d["candidates"]),
                   float(d["surface_m2"]), float(d["supported_m2"]))


@dataclass(frozen=True, eq=False)
class Chunk:
    """One printable piece: a closed mesh, its volume, where it sits in the print, and its base.

    ``bounds`` are the cuts of the root-to-leaf path with the side the chunk lies on
    (-1 negative, +1 positive); ``base_plane`` is the cut it rests on (``None``: the ground).
    ``build`` is the overhang analysis and build direction of the last slicing (``None``: not analysed).
    """

    id: int
    mesh: trimesh.Trimesh
    volume_m3: float
    order: int
    uav: int = -1
    base_plane: Plane | None = None
    bounds: tuple[tuple[Plane, int], ...] = field(default=())
    on_ground: bool = False  # also touches the ground (a chunk above a tilted cut can reach z = 0 too)
    build: BuildChoice | None = None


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
