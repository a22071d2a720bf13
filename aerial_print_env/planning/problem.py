"""The scheduling problem in index form: durations, material, precedence and conflicts of n chunks on k UAVs."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True, eq=False)
class Problem:
    """n chunks (indices in print order) on k UAVs.

    ``print_s`` (n,) print time; ``transit_s`` (n, k) one-way flight from UAV k's pad to chunk i;
    ``material_m3`` (n,) and ``capacities_m3`` (k,); ``preds[i]`` the chunks chunk i rests on;
    ``conflicts[i]`` the chunks too close to chunk i to be printed at the same time.
    """

    print_s: np.ndarray
    transit_s: np.ndarray
    material_m3: np.ndarray
    capacities_m3: np.ndarray
    preds: tuple[tuple[int, ...], ...]
    conflicts: tuple[frozenset[int], ...]

    def __post_init__(self) -> None:
        n, k = self.transit_s.shape
        if len(self.print_s) != n or len(self.material_m3) != n or len(self.preds) != n or len(self.conflicts) != n:
            raise ValueError("problem arrays disagree on the number of chunks")
        if len(self.capacities_m3) != k:
            raise ValueError(f"{len(self.capacities_m3)} capacities for {k} UAVs")
        for j, ps in enumerate(self.preds):
            if any(i >= j for i in ps):
                raise ValueError(f"chunk index {j} rests on {ps}: indices must be a topological order")

    @property
    def n(self) -> int:
        return len(self.print_s)

    @property
    def k(self) -> int:
        return len(self.capacities_m3)

    @cached_property
    def succs(self) -> tuple[tuple[int, ...], ...]:
        out: list[list[int]] = [[] for _ in range(self.n)]
        for j, ps in enumerate(self.preds):
            for i in ps:
                out[i].append(j)
        return tuple(tuple(s) for s in out)

    @cached_property
    def conflict_index(self) -> tuple[np.ndarray, ...]:
        """``conflicts[i]`` as a sorted index array per chunk, for vectorised look-ups."""
        return tuple(np.array(sorted(c), dtype=int) for c in self.conflicts)

    @cached_property
    def min_transit_s(self) -> np.ndarray:
        """The shortest one-way flight to each chunk over all pads (n,)."""
        return self.transit_s.min(axis=1)

    @cached_property
    def bottom_level(self) -> np.ndarray:
        """Critical-path priority: the longest chain of print times from each chunk to the end (n,)."""
        bl = np.zeros(self.n)
        for i in reversed(range(self.n)):  # indices are a topological order
            tail = max((bl[j] for j in self.succs[i]), default=0.0)
            bl[i] = self.print_s[i] + tail
        return bl

    def is_feasible(self, assignment: tuple[int, ...] | list[int]) -> bool:
        """Whether no UAV is given more material than it carries."""
        used = np.zeros(self.k)
        np.add.at(used, np.asarray(assignment, dtype=int), self.material_m3)
        return bool(np.all(used <= self.capacities_m3 * (1 + 1e-9) + 1e-15))
