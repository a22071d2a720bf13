"""Exact makespan of small problems: a mixed-integer program (HiGHS via scipy), assignment included.

Used to check heuristics and lower bounds on small instances. The model is the scheduler's own:
a UAV's job on chunk i is fly in (T[i, q]), print (P[i]), fly back (T[i, q]); jobs of one UAV do not
overlap; a chunk prints after every chunk it rests on has ended; conflicting chunks' prints do not
overlap; no UAV carries more material than its tank. Disjunctions are big-M constraints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import lil_matrix

from .problem import Problem


@dataclass(frozen=True)
class ExactResult:
    """The MILP's outcome: ``optimal`` when proven, the makespan found (s) and each chunk's UAV and print start."""

    optimal: bool
    makespan: float
    uav: tuple[int, ...]
    start: tuple[float, ...]


def exact_makespan(problem: Problem, node_limit: int = 100_000,
                   assignment: tuple[int, ...] | None = None, time_limit_s: float = 0.0) -> ExactResult | None:
    """The least makespan of ``problem`` (over all assignments, or for a fixed ``assignment``),
    or None when no feasible solution was found within ``node_limit`` branch-and-bound nodes of
    HiGHS (a count, so the answer does not depend on the machine's speed; ``optimal`` says whether
    it was proven). ``time_limit_s`` > 0 adds an opt-in wall-clock cap (0: off)."""
    if node_limit < 1 or time_limit_s < 0:
        raise ValueError(f"exact_makespan: node_limit must be >= 1 and time_limit_s >= 0 (0: off),"
                         f" got {node_limit!r} and {time_limit_s!r}")
    n, k = problem.n, problem.k
    P, T, m = problem.print_s, problem.transit_s, problem.material_m3
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    conflicts = [(i, j) for i, j in pairs if j in problem.conflicts[i]]
    # variables: s (n) | x (n*k) | C | y (conflict order) | z (same-UAV order)
    nx_, ny, nz = n * k, len(conflicts), len(pairs)
    S, X, CM, Y, Z = 0, n, n + nx_, n + nx_ + 1, n + nx_ + 1 + ny
    nv = Z + nz
    big = float(P.sum() + 2 * T.max(initial=0.0) * n + 1.0)
    rows: list[tuple[dict[int, float], float, float]] = []

    def x(i: int, q: int) -> int:
        return X + i * k + q

    for i in range(n):
        rows.append(({x(i, q): 1.0 for q in range(k)}, 1.0, 1.0))
        rows.append(({S + i: 1.0, **{x(i, q): -T[i, q] for q in range(k)}}, 0.0, np.inf))  # fly in first
        rows.append(({CM: 1.0, S + i: -1.0, **{x(i, q): -T[i, q] for q in range(k)}}, P[i], np.inf))  # land
        for j in problem.preds[i]:
            rows.append(({S + i: 1.0, S + j: -1.0}, P[j], np.inf))
    for q in range(k):
        rows.append(({x(i, q): m[i] for i in range(n)}, -np.inf, problem.capacities_m3[q] * (1 + 1e-9) + 1e-15))
    for c, (i, j) in enumerate(conflicts):  # y = 1: i before j
        rows.append(({S + j: 1.0, S + i: -1.0, Y + c: -big}, P[i] - big, np.inf))
        rows.append(({S + i: 1.0, S + j: -1.0, Y + c: big}, P[j], np.inf))
    for c, (i, j) in enumerate(pairs):  # z = 1: i's job before j's when both are on UAV q
        for q in range(k):
            gap_ij, gap_ji = P[i] + T[i, q] + T[j, q], P[j] + T[j, q] + T[i, q]
            rows.append(({S + j: 1.0, S + i: -1.0, Z + c: -big, x(i, q): -big, x(j, q): -big},
                         gap_ij - 3 * big, np.inf))
            rows.append(({S + i: 1.0, S + j: -1.0, Z + c: big, x(i, q): -big, x(j, q): -big},
                         gap_ji - 2 * big, np.inf))
    a = lil_matrix((len(rows), nv))
    lo, hi = np.empty(len(rows)), np.empty(len(rows))
    for r, (coef, low, high) in enumerate(rows):
        for v, val in coef.items():
            a[r, v] = val
        lo[r], hi[r] = low, high
    lb, ub = np.zeros(nv), np.full(nv, np.inf)
    ub[X:CM] = 1.0
    ub[Y:] = 1.0
    if assignment is not None:
        for i, q in enumerate(assignment):
            lb[x(i, int(q))] = 1.0
    integrality = np.zeros(nv)
    integrality[X:CM] = 1
    integrality[Y:] = 1
    cost = np.zeros(nv)
    cost[CM] = 1.0
    options: dict[str, float] = {"node_limit": node_limit}
    if time_limit_s > 0:
        options["time_limit"] = time_limit_s
    res = milp(cost, constraints=LinearConstraint(a.tocsr(), lo, hi), integrality=integrality,
               bounds=Bounds(lb, ub), options=options)
    if res.x is None:
        return None
    xs = res.x[X:CM].reshape(n, k)
    return ExactResult(bool(res.status == 0), float(res.x[CM]), tuple(int(q) for q in xs.argmax(axis=1)),
                       tuple(float(v) for v in res.x[S:X]))
