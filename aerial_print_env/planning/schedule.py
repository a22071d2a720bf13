"""Fleet schedules: list scheduling with critical-path priority, and the paper's sequential order.

A chunk's job on its UAV is: fly from the home pad to the chunk, print it, fly back. Its print
starts only after every chunk it rests on has been printed; a UAV does one job at a time; and
two chunks in conflict (too close for the separation rule) are never printed at the same time.
Transits are not bound by the separation rule: they are flown at approach height and
deconflicted by the flight stage.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .problem import Problem

_EPS = 1e-9

Packable = Callable[[list[int], np.ndarray], bool]


@dataclass(frozen=True, eq=False)
class Timing:
    """Per chunk index: UAV, departure from the pad, print start and end, return to the pad (s)."""

    uav: np.ndarray
    depart: np.ndarray
    start: np.ndarray
    end: np.ndarray
    ret: np.ndarray

    @property
    def makespan(self) -> float:
        """When the last UAV is back on its pad, s."""
        return float(self.ret.max()) if len(self.ret) else 0.0


def _earliest(t0: float, forbidden: list[tuple[float, float]]) -> float:
    """The earliest t >= t0 outside every open interval of ``forbidden``.

    A sweep over the intervals by their start: an interval that holds the current t pushes t to its
    end; once an interval starts at or after t, so do all later ones, and t is free. O(F log F),
    which matters because every list-scheduling step calls this once per candidate UAV.
    """
    return _sweep(t0, sorted(forbidden))


def _sweep(t0: float, forbidden: list[tuple[float, float]]) -> float:
    """:func:`_earliest` over intervals already sorted (by start, then end): several release times
    against the same intervals sort them once."""
    t = t0
    for lo, hi in forbidden:
        if lo + _EPS >= t:
            break
        if hi - _EPS > t:
            t = hi
    return t


def _free(s: float, busy: list[tuple[float, float]], before: float, after: float) -> bool:
    """Whether a job flying in ``before`` s ahead of print start ``s`` and back ``after`` s after it
    overlaps none of a UAV's ``busy`` (depart, return) windows."""
    return all(not (lo - after + _EPS < s < hi + before - _EPS) for lo, hi in busy)


def list_schedule(
    problem: Problem,
    assignment: tuple[int, ...] | None = None,
    priority: np.ndarray | None = None,
    packable: Packable | None = None,
) -> Timing:
    """Serial list scheduling: take the ready chunk of highest priority (default: critical path) and
    start it as early as its dependencies, its UAV and its conflicts allow (gaps are filled).

    With ``assignment`` None, each chunk goes to the UAV that can start it first among those whose
    remaining material covers it, such that ``packable(remaining chunks, remaining material)``
    still holds (so later chunks keep a UAV).
    """
    n, k = problem.n, problem.k
    prio = problem.bottom_level if priority is None else np.asarray(priority, dtype=float)
    P, T = problem.print_s, problem.transit_s
    uav = np.full(n, -1, dtype=int)
    depart, start, end, ret = (np.zeros(n) for _ in range(4))
    done = np.zeros(n, dtype=bool)
    busy: list[list[tuple[float, float]]] = [[] for _ in range(k)]
    left = problem.capacities_m3.astype(float).copy()
    waiting = [len(p) for p in problem.preds]
    ready = [(-prio[i], i) for i in range(n) if waiting[i] == 0]
    heapq.heapify(ready)
    neighbours = problem.conflict_index
    if assignment is None:
        T_max = T.max(axis=1)
        by_transit = np.argsort(T, axis=1, kind="stable")
    while ready:
        _, i = heapq.heappop(ready)
        p = P[i]
        t_dep = max((end[j] for j in problem.preds[i]), default=0.0)
        placed = neighbours[i][done[neighbours[i]]]
        clash = sorted(zip((start[placed] - p).tolist(), end[placed].tolist()))  # sorted once, swept per UAV
        need = problem.material_m3[i] * (1 - 1e-9)

        def keeps_packable(q: int) -> bool:
            if assignment is not None or packable is None:
                return True
            todo = ~done
            todo[i] = False
            rest = np.flatnonzero(todo).tolist()
            left_after = left.copy()
            left_after[q] -= problem.material_m3[i]
            return not rest or packable(rest, left_after)

        best: tuple[float, float, int] | None = None
        if assignment is None and t_dep >= T_max[i]:
            # Every UAV can be over the chunk by t_dep, so the least start on any UAV is the one the
            # conflicts alone allow; the nearest UAV free around it (fewest seconds back, then lowest
            # index) is the best option of the full comparison below, found without it.
            s = _sweep(t_dep, clash)
            for q in by_transit[i]:
                f = T[i, q]
                if left[q] >= need and (not busy[q] or _free(s, busy[q], f, p + f)):
                    if keeps_packable(q):
                        best = (s, s + p + f, int(q))
                    break
        if best is None:
            choices = [int(assignment[i])] if assignment is not None else [q for q in range(k) if left[q] >= need]
            options = []
            alone: dict[float, float] = {}  # earliest start by the conflicts alone, per release time
            for q in choices:
                f = b = T[i, q]
                t0 = max(t_dep, f)
                if t0 not in alone:
                    alone[t0] = _sweep(t0, clash)
                s = alone[t0]  # the least start on any UAV: taken when UAV q is free around it
                if busy[q] and not _free(s, busy[q], f, p + b):
                    s = _earliest(t0, clash + [(lo - p - b, hi + f) for lo, hi in busy[q]])
                options.append((s, s + p + b, q))
            options.sort()
            best = next(((s, r, q) for s, r, q in options if keeps_packable(q)), None)
        if best is None:
            raise ValueError(
                f"no UAV can take chunk index {i} ({problem.material_m3[i] * 1e3:.3f} L) and leave the"
                " remaining chunks packable"
            )
        s, r, q = best
        uav[i], start[i], end[i] = q, s, s + p
        depart[i], ret[i] = s - T[i, q], s + p + T[i, q]
        busy[q].append((depart[i], ret[i]))
        left[q] -= problem.material_m3[i]
        done[i] = True
        for j in problem.succs[i]:
            waiting[j] -= 1
            if waiting[j] == 0:
                heapq.heappush(ready, (-prio[j], j))
    if not done.all():
        raise ValueError("the precedence graph is not acyclic")
    return Timing(uav, depart, start, end, ret)


def reversed_problem(problem: Problem) -> Problem:
    """The same problem with time running backwards: successors become predecessors (indices mirrored)."""
    n = problem.n
    flip = lambda i: n - 1 - i  # noqa: E731
    return Problem(
        print_s=problem.print_s[::-1].copy(), transit_s=problem.transit_s[::-1].copy(),
        material_m3=problem.material_m3[::-1].copy(), capacities_m3=problem.capacities_m3,
        preds=tuple(tuple(sorted(flip(j) for j in problem.succs[flip(i)])) for i in range(n)),
        conflicts=tuple(frozenset(flip(j) for j in problem.conflicts[flip(i)]) for i in range(n)),
    )


def justified_schedule(problem: Problem, assignment: tuple[int, ...], passes: int = 3,
                       priority: np.ndarray | None = None) -> Timing:
    """List scheduling improved by forward-backward passes (justification): schedule backwards in
    order of the last forward end times, then forwards in order of the backward start times; keep
    the shortest forward schedule."""
    best = list_schedule(problem, assignment, priority)
    back = reversed_problem(problem)
    rev_assignment = tuple(assignment[::-1])
    current = best
    for _ in range(passes):
        r = list_schedule(back, rev_assignment, priority=current.end[::-1].copy())
        current = list_schedule(problem, assignment, priority=r.end[::-1].copy())
        if current.makespan < best.makespan - _EPS:
            best = current
        else:
            break
    return best


def perturbed_schedule(problem: Problem, assignment: tuple[int, ...], passes: int, seed: int,
                       spreads: tuple[float, ...] = (0.2, 0.5, 1.0),
                       on_pass: Callable[[], None] | None = None,
                       bases: tuple[np.ndarray, ...] = ()) -> Timing:
    """The best of list scheduling with the critical-path priority (and any other ``bases``) and
    ``passes`` seeded random perturbations of them (pass k scales each priority of base k mod the
    number of bases by a factor drawn from [1 - w, 1 + w], w = spreads[k % len(spreads)]), each
    followed by forward-backward justification."""
    priorities = (problem.bottom_level, *bases)
    best = justified_schedule(problem, assignment)
    for base in bases:
        t = justified_schedule(problem, assignment, priority=base)
        if t.makespan < best.makespan - _EPS:
            best = t
    rng = np.random.default_rng(seed)
    for k in range(passes):
        w = spreads[k % len(spreads)]
        prio = priorities[k % len(priorities)] * rng.uniform(1 - w, 1 + w, problem.n)
        t = justified_schedule(problem, assignment, priority=prio)
        if t.makespan < best.makespan - _EPS:
            best = t
        if on_pass is not None:
            on_pass()
    return best


def critical_waits(problem: Problem, timing: Timing, tol_s: float = 1e-6) -> list[tuple[tuple[int, ...], int]]:
    """The waits on a critical chain of ``timing``: pairs (blockers, b) where chunk b's print starts as
    the conflicting ``blockers`` end, walking back from the last landing through whatever binds each
    start (a chunk it rests on first, else the first blocker), latest wait first.

    The makespan is the length of that chain; it shortens only if some b on it stops waiting, so these
    are the moves worth trying first (job-shop local search's critical-arc neighbourhood)."""
    if problem.n == 0:
        return []
    i, waits, seen = int(np.argmax(timing.ret)), [], set()
    while i not in seen:
        seen.add(i)
        s = timing.start[i]
        by_pred = [j for j in problem.preds[i] if abs(timing.end[j] - s) <= tol_s]
        if by_pred:
            i = by_pred[0]
            continue
        blockers = tuple(sorted(j for j in problem.conflicts[i] if abs(timing.end[j] - s) <= tol_s))
        if not blockers:
            break
        waits.append((blockers, i))
        i = blockers[0]
    return waits


def order_search(problem: Problem, assignment: tuple[int, ...] | None, start: Timing, evaluations: int, seed: int,
                 on_eval: Callable[[], None] | None = None, packable: Packable | None = None,
                 temperature_s: float = 0.0, window: int = 0, critical_share: float = 0.0) -> Timing:
    """Local search over the list scheduler's priority order, from the order of ``start``'s print starts.

    Each step moves one chunk (seeded random) to another place in the order (anywhere, or at most
    ``window`` places away when ``window`` > 0) and list-schedules it; a move is kept when the makespan
    does not grow (sideways moves let the search cross plateaus), or, with ``temperature_s`` > 0, with
    probability exp(-growth / T), T cooling linearly from ``temperature_s`` to 0 over the evaluations
    (simulated annealing: the single-move descent stalls where two chains must trade places, and a
    few accepted setbacks let it reach such a trade). With ``critical_share`` > 0, that share of the
    moves is drawn from the current schedule's :func:`critical_waits` instead: a chunk b that waits goes
    just before the first of its blockers in the order, or one of them just after b (however far apart
    they are, whatever ``window``).
    With ``assignment`` None each decoded schedule
    also picks the UAVs (the nearest one free when the chunk can start, keeping the rest ``packable``),
    so the order alone is searched. Bounded by ``evaluations`` schedules and seeded, so it is
    deterministic whatever the machine's speed. The result is the best schedule seen, never worse
    than ``start``.
    """
    n = problem.n
    order = [int(i) for i in np.lexsort((np.arange(n), start.start))]

    def decode(seq: list[int]) -> Timing:
        prio = np.empty(n)
        prio[seq] = np.arange(n, 0, -1, dtype=float)
        return list_schedule(problem, assignment, prio, packable)

    current = decode(order)
    best = current if current.makespan < start.makespan - _EPS else start
    if n < 2:
        return best
    rng = np.random.default_rng(seed)
    waits = critical_waits(problem, current) if critical_share > 0 else []
    for e in range(evaluations):
        if waits and rng.random() < critical_share:
            blockers, b = waits[int(rng.integers(len(waits)))]
            if rng.random() < 0.5:  # b just before the first of its blockers in the order
                cand = [x for x in order if x != b]
                cand.insert(min(cand.index(a) for a in blockers), b)
            else:  # one of them just after b
                a = blockers[int(rng.integers(len(blockers)))]
                cand = [x for x in order if x != a]
                cand.insert(cand.index(b) + 1, a)
            if cand == order:
                continue
        else:
            if window > 0:
                i = int(rng.integers(n))
                j = min(max(i + int(rng.integers(-window, window + 1)), 0), n - 1)
            else:
                i, j = (int(x) for x in rng.integers(n, size=2))
            if i == j:
                continue
            cand = order.copy()
            cand.insert(j, cand.pop(i))
        t = decode(cand)
        if on_eval is not None:
            on_eval()
        growth = t.makespan - current.makespan
        temperature = temperature_s * (1.0 - e / evaluations)
        if growth <= _EPS or (temperature > 0 and rng.random() < np.exp(-growth / temperature)):
            order, current = cand, t
            if critical_share > 0:
                waits = critical_waits(problem, current)
            if t.makespan < best.makespan - _EPS:
                best = t
    return best


def sequential_schedule(problem: Problem, assignment: tuple[int, ...]) -> Timing:
    """The paper's schedule: chunks in print order, one job (fly in, print, fly back) at a time."""
    n = problem.n
    uav = np.asarray(assignment, dtype=int)
    depart, start, end, ret = (np.zeros(n) for _ in range(4))
    t = 0.0
    for i in range(n):
        f = problem.transit_s[i, uav[i]]
        depart[i], start[i] = t, t + f
        end[i] = start[i] + problem.print_s[i]
        ret[i] = t = end[i] + f
    return Timing(uav.copy(), depart, start, end, ret)
