"""Scores of BSP trees: the paper's coefficient of variation and the default look-ahead cost.

The paper scores a tree by the coefficient of variation (CV) of its leaves' volumes. Applied to
partial trees, plain CV prefers equal halves at every step and so ends far from uniform when the
number of chunks the fleet needs is not a power of two. The look-ahead cost scores a partial tree
by where it leads: with target chunk volume tau = V / K (K the fewest equal chunks the fleet can
carry), a leaf of volume v counts as k = max(round(v / tau), ceil(v / v_max)) final chunks of
v / k each (v_max the largest chunk a UAV can take), and the cost is the RMS deviation of those
predicted chunks from tau, divided by tau. On a finished tree of K chunks it equals the plain CV.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .binpack import lower_bound_bins

__all__ = ["CostModel", "coefficient_of_variation", "fewest_equal_chunks", "leaf_counts"]

_TOL = 1e-9


def coefficient_of_variation(volumes: Sequence[float]) -> float:
    """sigma / mu of the volumes (population standard deviation, as in the paper's Eq. 1)."""
    v = np.asarray(volumes, dtype=float)
    if v.size == 0 or v.mean() <= 0:
        return 0.0
    return float(v.std() / v.mean())


def fewest_equal_chunks(material: float, capacities: Sequence[float], limit: int = 100000,
                        max_chunk: float | None = None) -> int:
    """The fewest chunks K of equal material material / K that the fleet can carry between them
    (and, with ``max_chunk``, of at most that much material each)."""
    caps = np.asarray(capacities, dtype=float)
    k = max(1, lower_bound_bins(material, caps))
    if k == 0 or material > caps.sum() * (1 + _TOL):
        raise ValueError(
            f"the fleet carries {caps.sum() / 1e-3:.4g} L, less than the {material / 1e-3:.4g} L of material needed"
        )
    if max_chunk is not None:
        if not max_chunk > 0:
            raise ValueError(f"the largest chunk must hold > 0 m^3 of material, got {max_chunk!r}")
        k = max(k, math.ceil(material / max_chunk * (1 - _TOL)))
    while k <= limit:
        if np.floor(caps / (material / k) * (1 + _TOL)).sum() >= k:
            return k
        k += 1
    raise ValueError(f"no split into at most {limit} equal chunks fits the fleet's capacities")


def leaf_counts(volumes: np.ndarray, target: float, max_piece: float) -> np.ndarray:
    """How many final chunks each leaf is expected to become (at least 1, and enough to fit a UAV)."""
    v = np.asarray(volumes, dtype=float)
    by_target = np.floor(v / target + 0.5)
    by_fit = np.ceil(v / max_piece * (1 - _TOL))
    return np.maximum(1.0, np.maximum(by_target, by_fit))


@dataclass(frozen=True)
class CostModel:
    """How trees are scored: ``kind`` 'lookahead' or 'cv', plus weighted chunk-count and cut-area terms."""

    kind: str
    total_volume: float
    target: float
    max_piece: float
    weight_chunks: float = 0.0
    weight_cut_area: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("lookahead", "cv"):
            raise ValueError(f"cost kind must be 'lookahead' or 'cv', got {self.kind!r}")

    def score(self, volumes: Sequence[float], cut_area: float) -> float:
        """The cost of a tree with these leaf volumes (m^3) and total cut area (m^2)."""
        v = np.asarray(volumes, dtype=float)
        return float(self.score_split(v, v[:0], v[:0], np.array([cut_area]))[0]) if v.size else math.inf

    def shape_cost(self, volumes: Sequence[float]) -> float:
        """The cost without the weighted terms (plain CV or the look-ahead deviation)."""
        v = np.asarray(volumes, dtype=float)
        return float(self._primary(v, np.zeros(0), np.zeros(0))[0][0])

    def score_split(self, others: np.ndarray, below: np.ndarray, above: np.ndarray, cut_area: np.ndarray) -> np.ndarray:
        """Vectorised: the cost of the trees where one leaf is replaced by pieces ``below`` and ``above``.

        ``others`` are the volumes of the untouched leaves; ``below``/``above`` (N,) are the two new
        leaves of N candidate cuts (empty: score ``others`` alone); ``cut_area`` (N,) the trees' total
        cut areas.
        """
        primary, count = self._primary(np.asarray(others, float), np.asarray(below, float), np.asarray(above, float))
        return primary + self.weight_chunks * count + self.weight_cut_area * np.asarray(cut_area, float)

    def _primary(self, others: np.ndarray, below: np.ndarray, above: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        new = np.stack([below, above], axis=1) if below.size else np.zeros((1, 0))
        if self.kind == "cv":
            n = others.size + new.shape[1]
            total = others.sum() + new.sum(axis=1)
            mu = total / n
            sq = (others**2).sum() + (new**2).sum(axis=1)
            var = np.maximum(sq / n - mu**2, 0.0)
            return np.sqrt(var) / mu, np.full(mu.shape, float(n))
        tau = self.target
        k0 = leaf_counts(others, tau, self.max_piece)
        s0 = (((others - k0 * tau) ** 2) / k0).sum()
        kn = leaf_counts(new, tau, self.max_piece)
        s = s0 + (((new - kn * tau) ** 2) / kn).sum(axis=1)
        k = k0.sum() + kn.sum(axis=1)
        return np.sqrt(s / k) / tau, k
