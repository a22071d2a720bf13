"""Parallel schedule generation: at each event time, start a heaviest set of compatible chunks.

The serial list scheduler (:func:`schedule.list_schedule`) places chunks one by one in priority
order, each as early as it can; where most pairs of chunks conflict (the shelter's dome: at most
four chunks D apart), a high-priority chunk placed early can block three others that could have
printed together. This scheme walks forward in time instead: at each event (a print ends, a UAV
can reach a chunk) it starts, among the chunks ready then and clear of every running print, a set
of mutually compatible chunks of largest total weight (an exact maximum-weight clique of the
"may print together" graph among the candidates). Weights favour concurrency first and priority
second; seeded random perturbations of them give different schedules. Deterministic: bounded by
a count of passes, never by time.
"""

from __future__ import annotations

from typing import Callable

import networkx as nx
import numpy as np

from .problem import Problem
from .schedule import Packable, Timing

_EPS = 1e-9
_CANDIDATES_MAX = 40  # chunks considered at one event, heaviest first: bounds the exact clique search


def parallel_schedule(problem: Problem, weight: np.ndarray, packable: Packable | None = None) -> Timing:
    """One parallel-scheme schedule with positive integer-rounded ``weight`` per chunk (n,).

    Each started chunk takes the nearest UAV (fewest seconds of flight) that is back on its pad in
    time to reach it, carries its material, and leaves the chunks still to start ``packable``.
    Raises ValueError when some chunk can never be started (the tanks are stranded).
    """
    n, k = problem.n, problem.k
    P, T, m = problem.print_s, problem.transit_s, problem.material_m3
    w = np.maximum(np.rint(np.asarray(weight, dtype=float)), 1).astype(np.int64)
    uav = np.full(n, -1, dtype=int)
    depart, start, end, ret = (np.zeros(n) for _ in range(4))
    back = np.zeros(k)  # when each UAV is next on its pad
    left = problem.capacities_m3.astype(float).copy()
    waiting = np.array([len(p) for p in problem.preds])
    ready_at = np.zeros(n)
    started = np.zeros(n, dtype=bool)
    running: list[int] = []
    t = 0.0

    def uav_for(i: int) -> int | None:
        ok = np.flatnonzero((left >= m[i] * (1 - 1e-9)) & (back + T[i] <= t + _EPS) & (T[i] <= t + _EPS))
        for q in ok[np.argsort(T[i, ok], kind="stable")]:
            rest = [j for j in range(n) if not started[j] and j != i]
            after = left.copy()
            after[q] -= m[i]
            if packable is None or not rest or packable(rest, after):
                return int(q)
        return None

    while not started.all():
        running = [j for j in running if end[j] > t + _EPS]
        cand = [i for i in range(n) if not started[i] and waiting[i] == 0 and ready_at[i] <= t + _EPS
                and not any(j in problem.conflicts[i] for j in running)]
        cand = sorted(cand, key=lambda i: (-w[i], i))[:_CANDIDATES_MAX]
        if cand:
            g = nx.Graph()
            g.add_nodes_from((i, {"w": int(w[i])}) for i in cand)
            g.add_edges_from((i, j) for x, i in enumerate(cand) for j in cand[x + 1:] if j not in problem.conflicts[i])
            chosen, _ = nx.max_weight_clique(g, weight="w")
            for i in sorted(chosen, key=lambda i: (-w[i], i)):
                q = uav_for(i)
                if q is None:
                    continue
                uav[i], start[i], end[i] = q, t, t + P[i]
                depart[i], ret[i] = t - T[i, q], t + P[i] + T[i, q]
                back[q], left[q] = ret[i], left[q] - m[i]
                started[i] = True
                running.append(i)
                for s in problem.succs[i]:
                    waiting[s] -= 1
                    ready_at[s] = max(ready_at[s], end[i])
        events = [end[j] for j in running if end[j] > t + _EPS]
        for i in range(n):  # when a UAV with room for it can next be over each ready chunk
            room = left >= m[i] * (1 - 1e-9)
            if not started[i] and waiting[i] == 0 and room.any():
                events.append(max(ready_at[i], float(np.min(np.maximum(back + T[i], T[i])[room]))))
        events = [e for e in events if e > t + _EPS]
        if not events:
            if started.all():
                break
            raise ValueError(f"{int((~started).sum())} chunks can never start: no UAV left can take them"
                             " and keep the rest packable")
        t = min(events)
    return Timing(uav, depart, start, end, ret)


def randomised_parallel(problem: Problem, priority: np.ndarray, passes: int, seed: int,
                        packable: Packable | None = None, on_pass: Callable[[], None] | None = None) -> Timing | None:
    """The shortest of ``passes`` parallel-scheme schedules (the first with weights 1 + priority / max,
    scaled to integers; the others with seeded random emphasis on the priority and per-chunk noise),
    or None when ``passes`` is 0 or no pass finds a schedule."""
    pr = np.asarray(priority, dtype=float)
    pr = pr / pr.max() if pr.size and pr.max() > 0 else np.zeros_like(pr)
    rng = np.random.default_rng(seed)
    best: Timing | None = None
    for k in range(passes):
        emphasis, noise = 1.0, np.ones(problem.n)
        if k > 0:
            emphasis, noise = rng.uniform(0.5, 3.0), rng.uniform(0.7, 1.3, problem.n)
        try:
            t = parallel_schedule(problem, 1e6 * (1.0 + emphasis * pr * noise), packable)
        except ValueError:
            t = None
        if t is not None and (best is None or t.makespan < best.makespan - _EPS):
            best = t
        if on_pass is not None:
            on_pass()
    return best
