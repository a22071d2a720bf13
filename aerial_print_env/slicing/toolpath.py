"""The toolpath: the one representation of G-code inside the package (SI units, world frame)."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np


class MoveType(enum.IntEnum):
    """What a segment does; the names match the ``;TYPE:`` comments of the G-code."""

    TRAVEL = 0
    WALL_OUTER = 1
    WALL_INNER = 2
    FILL = 3
    SKIN = 4
    SUPPORT = 5
    OTHER = 6


@dataclass(frozen=True, eq=False)
class Toolpath:
    """N straight segments, in print order.

    Arrays: ``start``/``end`` (N, 3) nozzle positions in m, ``volume`` (N,) extruded material in
    m^3 (0 for travel), ``feed`` (N,) in m/s, ``layer`` (N,) int, ``kind`` (N,) MoveType values,
    ``tool_axis`` (N, 3) unit vector from the nozzle tip up the extruder (0, 0, 1 when planar).
    """

    start: np.ndarray
    end: np.ndarray
    volume: np.ndarray
    feed: np.ndarray
    layer: np.ndarray
    kind: np.ndarray
    tool_axis: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.start)
        for name in ("end", "volume", "feed", "layer", "kind", "tool_axis"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"toolpath array '{name}' has {len(getattr(self, name))} rows, expected {n}")
        for name in ("start", "end", "volume", "feed", "tool_axis"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"toolpath array '{name}' holds a non-finite value")

    def __len__(self) -> int:
        return len(self.start)

    @property
    def length(self) -> np.ndarray:
        """Length of each segment, m."""
        return np.linalg.norm(self.end - self.start, axis=1)

    @property
    def extruding(self) -> np.ndarray:
        """Mask of the segments that lay material."""
        return self.volume > 0

    @property
    def total_volume(self) -> float:
        return float(self.volume.sum())

    @property
    def n_layers(self) -> int:
        return int(len(np.unique(self.layer))) if len(self) else 0

    def select(self, mask: np.ndarray) -> "Toolpath":
        """The sub-toolpath of the segments where ``mask`` holds (order kept)."""
        return Toolpath(*(getattr(self, f)[mask] for f in
                          ("start", "end", "volume", "feed", "layer", "kind", "tool_axis")))

    @classmethod
    def concatenate(cls, parts: "list[Toolpath]") -> "Toolpath":
        if not parts:
            return cls.empty()
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                     ("start", "end", "volume", "feed", "layer", "kind", "tool_axis")))

    @classmethod
    def empty(cls) -> "Toolpath":
        z3 = np.zeros((0, 3))
        return cls(z3, z3.copy(), np.zeros(0), np.zeros(0), np.zeros(0, dtype=int),
                   np.zeros(0, dtype=np.int8), z3.copy())
