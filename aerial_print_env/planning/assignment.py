"""Which UAV prints which chunk: feasible by material (exact bin packing), best by makespan (local search).

Each UAV may print several chunks while its material lasts. Start points are the exact packing
of the chunker's bin packer, the chunker's own assignment, and a greedy one made while list
scheduling (each chunk to the UAV that can start it first, as long as the chunks left still
pack); then moves (one chunk to another UAV with room) and swaps (two chunks trade UAVs) that
keep every UAV within its material are tried, keeping any that shortens the schedule. The
search is deterministic: it is bounded by a number of evaluations, and the bin packings by a number
of branch-and-bound nodes, not by time (a wall-clock cap is an explicit opt-in, see
:class:`PackLimit` and :func:`improve`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..geometry.binpack import BinPackingTimeout, pack
from .errors import PlanningError
from .problem import Problem

Score = tuple[float, float]
Objective = Callable[[tuple[int, ...]], Score]


@dataclass(frozen=True)
class PackLimit:
    """How far one exact bin packing may search: ``nodes`` branch-and-bound nodes (deterministic), or,
    with the opt-in ``seconds`` > 0, that wall-clock budget instead (speed-dependent)."""

    nodes: int
    seconds: float = 0.0

    def pack(self, sizes: np.ndarray, capacities: np.ndarray) -> tuple[int, ...] | None:
        """:func:`geometry.binpack.pack` within this limit."""
        if self.seconds > 0:
            return pack(sizes, capacities, time_limit_s=self.seconds)
        return pack(sizes, capacities, node_limit=self.nodes)


def exact_assignment(problem: Problem, limit: PackLimit) -> tuple[int, ...]:
    """A material-feasible assignment from the exact bin packer, or :class:`PlanningError`."""
    try:
        result = limit.pack(problem.material_m3, problem.capacities_m3)
    except BinPackingTimeout as exc:
        raise PlanningError(f"cannot share the chunks among the UAVs: {exc}") from exc
    if result is None:
        raise PlanningError(
            f"the chunks ({', '.join(f'{m * 1e3:.3f}' for m in problem.material_m3)} L of material) cannot be"
            f" shared among UAVs carrying {', '.join(f'{c * 1e3:.3f}' for c in problem.capacities_m3)} L"
        )
    return tuple(int(q) for q in result)


def packable(problem: Problem, limit: PackLimit) -> Callable[[list[int], np.ndarray], bool]:
    """A test: do chunks ``rest`` still fit in the material ``left`` of each UAV (exact within ``limit``;
    undecided counts as no)?"""

    def check(rest: list[int], left: np.ndarray) -> bool:
        sizes = problem.material_m3[rest]
        if sizes.sum() > left.sum() * (1 + 1e-9):
            return False
        try:
            return limit.pack(sizes, np.maximum(left, 0.0)) is not None
        except BinPackingTimeout:
            return False

    return check


def quick_packable(problem: Problem, limit: PackLimit) -> Callable[[list[int], np.ndarray], bool]:
    """:func:`packable` with a sufficient test first: each UAV takes at least floor(left / largest chunk
    left) of any of the chunks left, so when those counts add up to the chunks left they pack without
    a search. Only when that test fails is the exact (node-bounded) packing asked, so a list schedule
    that picks its own UAVs stays fast whenever the tanks have room to spare (the shelter: three
    chunks fit any tank)."""
    exact = packable(problem, limit)

    def check(rest: list[int], left: np.ndarray) -> bool:
        sizes = problem.material_m3[rest]
        largest = float(sizes.max()) if len(sizes) else 0.0
        if largest <= 0.0 or np.floor(np.maximum(left, 0.0) * (1 + 1e-9) / largest).sum() >= len(rest):
            return True
        return exact(rest, left)

    return check


def _moves(problem: Problem, a: tuple[int, ...], order: Sequence[int]) -> list[tuple[int, ...]]:
    """Every neighbour of ``a`` by one move or one swap that keeps all UAVs within their material."""
    used = np.zeros(problem.k)
    np.add.at(used, np.asarray(a), problem.material_m3)
    room = problem.capacities_m3 * (1 + 1e-9) - used
    m = problem.material_m3
    out: list[tuple[int, ...]] = []
    for i in order:
        for q in range(problem.k):
            if q != a[i] and m[i] <= room[q]:
                b = list(a)
                b[i] = q
                out.append(tuple(b))
    for x, i in enumerate(order):
        for j in order[x + 1:]:
            qi, qj = a[i], a[j]
            if qi == qj:
                continue
            if m[j] - m[i] <= room[qi] and m[i] - m[j] <= room[qj]:
                b = list(a)
                b[i], b[j] = qj, qi
                out.append(tuple(b))
    return out


def improve(
    problem: Problem,
    objective: Objective,
    starts: Sequence[tuple[int, ...]],
    max_evaluations: int,
    time_limit_s: float = 0.0,
) -> tuple[tuple[int, ...], Score, int]:
    """Best of the feasible ``starts``, then first-improvement local search over moves and swaps.

    Bounded by ``max_evaluations`` distinct assignments scored; ``time_limit_s`` > 0 is an opt-in
    wall-clock cap besides (0: off), which makes the result depend on the machine's speed.
    Returns the assignment, its score and the number of evaluations spent.
    """
    if time_limit_s < 0:
        raise PlanningError(f"the assignment search's time_limit_s must be >= 0 (0: off), got {time_limit_s!r}")
    deadline = time.monotonic() + time_limit_s if time_limit_s > 0 else float("inf")
    seen: dict[tuple[int, ...], Score] = {}

    def score(a: tuple[int, ...]) -> Score:
        if a not in seen:
            seen[a] = objective(a)
        return seen[a]

    feasible = [tuple(int(q) for q in s) for s in starts if len(s) == problem.n and problem.is_feasible(s)]
    if not feasible:
        raise PlanningError("no feasible start assignment for the local search")
    best = min(feasible, key=score)
    best_score = score(best)
    order = list(np.argsort(-problem.print_s, kind="stable"))
    improved = True
    while improved and len(seen) < max_evaluations and time.monotonic() < deadline:
        improved = False
        for cand in _moves(problem, best, order):
            if len(seen) >= max_evaluations or time.monotonic() >= deadline:
                break
            if cand in seen:
                continue
            sc = score(cand)
            if sc < best_score:
                best, best_score, improved = cand, sc, True
                break
    return best, best_score, len(seen)
