"""Lower bounds on the makespan of any schedule of a problem, whatever the assignment.

The critical path, the total work over the number of UAVs, and a one-machine bound: chunks in
pairwise conflict print one after another, between the earliest any of them can start (its head:
the chain below it) and the least time that must follow (its tail: the chain above it). And its
generalisation to chunks of which at most ``alpha`` can print at once (``alpha`` the independence
number of their conflict graph): their prints take at least (sum of prints) / alpha between the
earliest head and the latest-needed tail, which bounds the upper part of a dome where two or
three chunks fit apart but never a whole ring's worth. The strongest of these is the fractional
one: a chunk and its ancestors never print together either, so at every instant the chunks of a
set that are printing form an independent set of the "never together" graph (conflicts plus
rests-on ancestry); for any weights w >= 0, integrating w over the set's printing instants gives
span >= (sum of w_i P_i) / (heaviest independent set under w). Column generation (an LP over
independent sets, HiGHS) picks the weights; every candidate w is checked with an exact heaviest
independent set, so the bound holds whether or not the LP has converged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import networkx as nx
import numpy as np
from scipy.optimize import linprog

from .problem import Problem

_EXACT_CLIQUE_MAX = 64  # chunks up to which the heaviest conflict clique is found exactly
_EXACT_ALPHA_MAX = 64  # chunks up to which a set's independence number is found exactly
_FRACTIONAL_MAX = 400  # chunks up to which the fractional (LP) bound is computed
_COLUMN_ROUNDS = 60  # column-generation rounds per set of chunks
_WEIGHT_SCALE = 1e6  # integer weights for the exact heaviest independent set, rounded up


@dataclass(frozen=True)
class LowerBound:
    """Lower bounds on any schedule's makespan (s), whatever the assignment."""

    critical_path_s: float
    work_s: float
    conflict_s: float
    concurrency_s: float = 0.0
    fractional_s: float = 0.0

    @property
    def value(self) -> float:
        return max(self.critical_path_s, self.work_s, self.conflict_s, self.concurrency_s, self.fractional_s)

    def to_json(self) -> dict:
        return {"lower_bound_s": self.value, "critical_path_s": self.critical_path_s,
                "work_per_uav_s": self.work_s, "conflict_clique_s": self.conflict_s,
                "concurrency_s": self.concurrency_s, "fractional_s": self.fractional_s}


def heads_and_tails(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """Earliest print start of each chunk (shortest flight in, prints of the chain below) and the
    least time from its print end to the last landing (prints of the chain above, shortest flight back)."""
    n, P, f = problem.n, problem.print_s, problem.min_transit_s
    head, tail = np.zeros(n), np.zeros(n)
    for i in range(n):
        head[i] = max(f[i], max((head[j] + P[j] for j in problem.preds[i]), default=0.0))
    for i in reversed(range(n)):
        tail[i] = max(f[i], max((P[j] + tail[j] for j in problem.succs[i]), default=0.0))
    return head, tail


def _one_machine_bound(clique: list[int], head: np.ndarray, P: np.ndarray, tail: np.ndarray) -> float:
    """Chunks in pairwise conflict print one after another: for every subset picked by a head and
    a tail threshold, (smallest head) + (sum of prints) + (smallest tail) bounds the makespan."""
    best = 0.0
    for h in {head[i] for i in clique}:
        for t in {tail[i] for i in clique}:
            members = [i for i in clique if head[i] >= h and tail[i] >= t]
            if members:
                best = max(best, h + float(P[members].sum()) + t)
    return best


def _greedy_clique(problem: Problem, seed: int, order: list[int]) -> list[int]:
    clique = [seed]
    for j in order:
        if j != seed and all(j in problem.conflicts[i] for i in clique):
            clique.append(j)
    return clique


def _serial_release(members: list[int], ready: np.ndarray, P: np.ndarray) -> float:
    """Chunks in pairwise conflict that must all end before some time: the last of them ends no
    earlier than max over h of (h + prints of those ready at h or later)."""
    acc, best = 0.0, 0.0
    for i in sorted(members, key=lambda i: ready[i], reverse=True):
        acc += P[i]
        best = max(best, ready[i] + acc)
    return best


def _strengthen(problem: Problem, head: np.ndarray, tail: np.ndarray, cliques: list[list[int]]) -> None:
    """Raise heads (tails) in place: a chunk starts only after all its ancestors (descendants) in a
    conflict clique have been printed one after another."""
    n, P = problem.n, problem.print_s
    anc: list[set[int]] = [set() for _ in range(n)]
    for i in range(n):
        for j in problem.preds[i]:
            anc[i] |= anc[j] | {j}
    desc: list[set[int]] = [set() for _ in range(n)]
    for i in reversed(range(n)):
        for j in problem.succs[i]:
            desc[i] |= desc[j] | {j}
    for i in range(n):
        h = max((head[j] + P[j] for j in problem.preds[i]), default=head[i])
        for c in cliques:
            members = [j for j in c if j in anc[i]]
            if len(members) > 1:
                h = max(h, _serial_release(members, head, P))
        head[i] = max(head[i], h)
    for i in reversed(range(n)):
        t = max((P[j] + tail[j] for j in problem.succs[i]), default=tail[i])
        for c in cliques:
            members = [j for j in c if j in desc[i]]
            if len(members) > 1:
                t = max(t, _serial_release(members, tail, P))
        tail[i] = max(tail[i], t)


def lower_bound(problem: Problem, windows: Windows | None = None) -> LowerBound:
    """Lower bounds: the critical path (shortest flight in and out, prints along the longest chain);
    the total work (prints plus shortest round trips) over the number of UAVs; and sets of pairwise
    conflicting chunks, whose prints run one after another between their earliest possible start
    and the chains that must follow them (a one-machine bound with heads and tails, the heads and
    tails themselves raised by the conflict sets among each chunk's ancestors and descendants); and
    the concurrency and fractional bounds over sets of which only a few chunks can print at once.
    ``windows`` (from :func:`raised_windows`, made earlier) saves computing them again; the bound is
    the same either way."""
    n, P, f = problem.n, problem.print_s, problem.min_transit_s
    if n == 0:
        return LowerBound(0.0, 0.0, 0.0)
    head, tail = heads_and_tails(problem)
    critical = float(np.max(head + P + tail))
    work = float(np.sum(P + 2 * f) / problem.k)
    cliques = conflict_cliques(problem)
    _strengthen(problem, head, tail, cliques)
    conflict = max([_one_machine_bound(c, head, P, tail) for c in cliques] + [float(np.max(head + P + tail))])
    if windows is None:
        windows = raised_windows(problem, head, tail)
    return LowerBound(critical, work, float(conflict), concurrency_bound(problem, head, tail),
                      fractional_bound(problem, windows))


def independence_number(problem: Problem, members: list[int]) -> int:
    """The most of ``members`` that can print at once: the independence number of their conflict graph,
    exact (a largest clique of the complement) up to 64 members, else a greedy colouring of the
    complement (a clique cover, never below the independence number, so bounds stay valid)."""
    if len(members) <= 1:
        return len(members)
    comp = nx.Graph()
    comp.add_nodes_from(members)
    comp.add_edges_from((i, j) for x, i in enumerate(members) for j in members[x + 1:]
                        if j not in problem.conflicts[i])
    if len(members) <= _EXACT_ALPHA_MAX:
        return len(nx.max_weight_clique(comp, weight=None)[0])
    return 1 + max(nx.greedy_color(nx.complement(comp), strategy="largest_first").values())


def concurrency_bound(problem: Problem, head: np.ndarray, tail: np.ndarray) -> float:
    """For nested sets of chunks (those whose head is at least h, or whose tail is at least t): at most
    alpha of a set print at once, so min head + (sum of prints) / alpha + min tail bounds the makespan."""
    n, P = problem.n, problem.print_s
    best = 0.0
    seen: set[tuple[int, ...]] = set()
    for key in (head, tail):
        for threshold in sorted(set(key.tolist())):
            members = tuple(i for i in range(n) if key[i] >= threshold)
            if len(members) < 2 or members in seen:
                continue
            seen.add(members)
            alpha = independence_number(problem, list(members))
            idx = list(members)
            best = max(best, float(head[idx].min() + P[idx].sum() / alpha + tail[idx].min()))
    return best


def conflict_cliques(problem: Problem) -> list[list[int]]:
    """Sets of pairwise conflicting chunks (two or more): a greedy one from every chunk by print time,
    and the heaviest one exactly on problems of up to 64 chunks."""
    n, P = problem.n, problem.print_s
    g = nx.Graph()
    g.add_nodes_from(range(n))
    g.add_edges_from((i, j) for i in range(n) for j in problem.conflicts[i] if i < j)
    scale = 1e3  # integer weights in ms, rounded down
    for i in range(n):
        g.nodes[i]["w"] = int(np.floor(P[i] * scale))
    by_print = [int(i) for i in np.argsort(-P, kind="stable")]
    found = [_greedy_clique(problem, i, by_print) for i in range(n)]
    if n <= _EXACT_CLIQUE_MAX:  # exact search is exponential in the worst case; greedy cliques stay valid
        found.append(nx.max_weight_clique(g, weight="w")[0])
    return [list(c) for c in sorted({tuple(sorted(c)) for c in found if len(c) > 1})]


def conflict_priority(problem: Problem) -> np.ndarray:
    """A list-scheduling priority that sees conflicts: each chunk's print time plus its tail raised by
    the conflict sets among its descendants (the least time that must follow it), per chunk (n,)."""
    head, tail = heads_and_tails(problem)
    _strengthen(problem, head, tail, conflict_cliques(problem))
    return problem.print_s + tail


def never_together(problem: Problem) -> list[set[int]]:
    """Per chunk, the chunks never printing at the same time as it: conflicts, ancestors, descendants."""
    n = problem.n
    anc: list[set[int]] = [set() for _ in range(n)]
    for i in range(n):
        for j in problem.preds[i]:
            anc[i] |= anc[j] | {j}
    out = [set(problem.conflicts[i]) | anc[i] for i in range(n)]
    for i in range(n):
        for j in anc[i]:
            out[j].add(i)
    return out


def _heaviest_independent(apart: nx.Graph, w: dict[int, float]) -> tuple[float, list[int]]:
    """An upper bound on the heaviest independent set's weight (exact, weights rounded up) and the set.

    ``apart`` joins the chunks that may print together, so its cliques are the independent sets."""
    g = apart.copy()
    for i in g.nodes:
        g.nodes[i]["w"] = int(math.ceil(w[i] * _WEIGHT_SCALE))
    members, weight = nx.max_weight_clique(g, weight="w")
    return weight / _WEIGHT_SCALE, sorted(members)


def fractional_span(problem: Problem, members: list[int], apart: nx.Graph,
                    pool: list[frozenset[int]] | None = None) -> float:
    """A lower bound on the time from the first print start to the last print end of ``members``:
    max over weights w >= 0 of (sum w_i P_i) / (heaviest independent set under w), w from column generation.

    ``apart`` is the may-print-together graph (its cliques are the independent sets); ``pool`` holds
    independent sets found before (reused when inside ``members``, and extended)."""
    P = problem.print_s
    idx = {c: r for r, c in enumerate(members)}
    sub = apart.subgraph(members)
    cols = [frozenset({c}) for c in members]
    if pool is not None:
        cols += [c for c in pool if len(c) > 1 and c <= idx.keys()]
    cols = list(dict.fromkeys(cols))
    weights = P[members]
    best = 0.0
    for _ in range(_COLUMN_ROUNDS):
        A = np.zeros((len(members), len(cols)))
        for k, col in enumerate(cols):
            A[[idx[c] for c in col], k] = 1.0
        res = linprog(np.ones(len(cols)), A_ub=-A, b_ub=-weights, bounds=(0, None), method="highs")
        if res.status != 0 or res.ineqlin is None:
            break
        w = np.maximum(-np.asarray(res.ineqlin.marginals, dtype=float), 0.0)
        if not w.any():
            break
        heaviest, new = _heaviest_independent(sub, {c: float(w[idx[c]]) for c in members})
        if heaviest <= 0:
            break
        best = max(best, float(weights @ w) / heaviest)
        col = frozenset(new)
        if heaviest <= 1.0 + 1e-9 or col in cols:
            break  # no independent set prices out: the LP optimum (rounding aside) is reached
        cols.append(col)
        if pool is not None:
            pool.append(col)
    return best


def _raised_by_ancestry(problem: Problem, head: np.ndarray, tail: np.ndarray, apart: nx.Graph,
                        pool: list[frozenset[int]]) -> tuple[np.ndarray, np.ndarray]:
    """Heads (tails) raised by the fractional span of each chunk's ancestors (descendants): a chunk
    starts only after all the chunks below it have been printed, at most an independent set at a time."""
    n, P = problem.n, problem.print_s
    head, tail = head.copy(), tail.copy()
    anc: list[frozenset[int]] = []
    for i in range(n):
        anc.append(frozenset().union(*(anc[j] | {j} for j in problem.preds[i])))
    desc: list[frozenset[int]] = [frozenset()] * n
    for i in reversed(range(n)):
        desc[i] = frozenset().union(*(desc[j] | {j} for j in problem.succs[i]))
    spans: dict[frozenset[int], float] = {}
    for i in range(n):  # indices are a topological order: ancestors' heads are final
        if len(anc[i]) > 1:
            if anc[i] not in spans:
                spans[anc[i]] = fractional_span(problem, sorted(anc[i]), apart, pool)
            head[i] = max(head[i], float(min(head[j] for j in anc[i])) + spans[anc[i]])
        head[i] = max(head[i], max((head[j] + P[j] for j in problem.preds[i]), default=0.0))
    spans.clear()
    for i in reversed(range(n)):
        if len(desc[i]) > 1:
            if desc[i] not in spans:
                spans[desc[i]] = fractional_span(problem, sorted(desc[i]), apart, pool)
            tail[i] = max(tail[i], float(min(tail[j] for j in desc[i])) + spans[desc[i]])
        tail[i] = max(tail[i], max((P[j] + tail[j] for j in problem.succs[i]), default=0.0))
    return head, tail


@dataclass(frozen=True, eq=False)
class Windows:
    """Per chunk (n,): the earliest print start (``head``, s) and the least time from its print end to the
    last landing (``tail``, s), raised by the fractional span of its ancestors and descendants; with the
    may-print-together graph ``apart`` and the independent sets found on the way (``pool``, reused)."""

    head: np.ndarray
    tail: np.ndarray
    apart: nx.Graph
    pool: list[frozenset[int]]


def raised_windows(problem: Problem, head: np.ndarray | None = None, tail: np.ndarray | None = None) -> Windows:
    """Heads and tails (default: the clique-strengthened ones of :func:`lower_bound`) raised by the
    fractional span of each chunk's ancestors and descendants (up to 400 chunks; beyond, as given)."""
    n = problem.n
    if head is None or tail is None:
        head, tail = heads_and_tails(problem)
        _strengthen(problem, head, tail, conflict_cliques(problem))
    pool: list[frozenset[int]] = []
    if not 2 <= n <= _FRACTIONAL_MAX:
        return Windows(head.copy(), tail.copy(), nx.Graph(), pool)
    never = never_together(problem)
    apart = nx.Graph()
    apart.add_nodes_from(range(n))
    apart.add_edges_from((i, j) for i in range(n) for j in range(i + 1, n) if j not in never[i])
    head, tail = _raised_by_ancestry(problem, head, tail, apart, pool)
    return Windows(head, tail, apart, pool)


def fractional_bound(problem: Problem, windows: Windows) -> float:
    """For nested sets of chunks (raised head at least h, or raised tail at least t): min head + fractional
    span + min tail bounds the makespan (the span counting conflicts and ancestry, see :func:`fractional_span`)."""
    n = problem.n
    if n < 2 or n > _FRACTIONAL_MAX:
        return 0.0
    head, tail, apart, pool = windows.head, windows.tail, windows.apart, windows.pool
    best = float(np.max(head + problem.print_s + tail))
    seen: set[tuple[int, ...]] = set()
    for key in (head, tail):
        for threshold in sorted(set(key.tolist())):
            members = tuple(i for i in range(n) if key[i] >= threshold)
            if not members or members in seen:
                continue
            seen.add(members)
            idx = list(members)
            span = fractional_span(problem, idx, apart, pool)
            best = max(best, float(head[idx].min() + span + tail[idx].min()))
    return best
