"""Lower bounds: critical path, work per UAV, one-machine, concurrency and fractional bounds, checked against
exact optima."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from aerial_print_env.planning.bounds import (
    conflict_priority, heads_and_tails, independence_number, lower_bound, never_together, raised_windows,
)
from aerial_print_env.planning.exact import exact_makespan
from aerial_print_env.planning.problem import Problem
from aerial_print_env.planning.schedule import list_schedule

from .conftest import problem


def test_work_bound() -> None:
    p = problem([10, 10, 10, 10], [(), (), (), ()], k=2)
    assert lower_bound(p).work_s == pytest.approx((40 + 8) / 2)


def test_conflict_bound_uses_heads_and_tails() -> None:
    """Two conflicting chunks both wait for a long chunk below: 1 + 50 + (10 + 10) + 1."""
    p = problem([50, 10, 10], [(), (0,), (0,)], conflicts=[(1, 2)], k=3)
    lb = lower_bound(p)
    assert lb.critical_path_s == pytest.approx(62)
    assert lb.conflict_s == pytest.approx(72)
    assert list_schedule(p, (0, 1, 2)).makespan == pytest.approx(72)


def test_heads_grow_when_the_chunks_below_conflict() -> None:
    """A and B (in conflict) both carry C: C starts after both, one after the other."""
    p = problem([10, 10, 5], [(), (), (0, 1)], conflicts=[(0, 1)], k=3)
    head, tail = heads_and_tails(p)
    assert head.tolist() == [1, 1, 11] and tail.tolist() == [6, 6, 1]
    lb = lower_bound(p)
    assert lb.critical_path_s == pytest.approx(17)
    assert lb.conflict_s == pytest.approx(1 + 20 + 5 + 1)
    assert list_schedule(p, (0, 1, 2)).makespan == pytest.approx(lb.value)


def test_concurrency_bound_on_a_ring_where_two_fit_apart() -> None:
    """Five chunks in a 5-cycle of non-conflicts: at most 2 print at once, so 50 / 2 + flights."""
    near = [(i, j) for i in range(5) for j in range(i + 1, 5) if (j - i) % 5 not in (1, 4)]
    p = problem([10] * 5, [()] * 5, conflicts=near, k=5)
    assert independence_number(p, list(range(5))) == 2
    lb = lower_bound(p)
    assert lb.concurrency_s == pytest.approx(1 + 50 / 2 + 1)
    assert lb.conflict_s < lb.concurrency_s == lb.value
    assert list_schedule(p, tuple(range(5))).makespan >= lb.value - 1e-9


def test_concurrency_bound_is_the_one_machine_bound_on_a_clique() -> None:
    p = problem([10, 20, 5], [(), (), ()], conflicts=[(0, 1), (0, 2), (1, 2)], k=3)
    lb = lower_bound(p)
    assert lb.concurrency_s == pytest.approx(lb.conflict_s) == pytest.approx(37)


def test_conflict_priority_counts_the_clique_above() -> None:
    """Chunk 0 carries three chunks that conflict with one another: its tail is their serial print."""
    p = problem([10, 10, 10, 10, 25], [(), (0,), (0,), (0,), ()], conflicts=[(1, 2), (1, 3), (2, 3)], k=5)
    prio = conflict_priority(p)
    assert prio[0] == pytest.approx(10 + 30 + 1)
    assert p.bottom_level[0] == pytest.approx(20)  # the plain critical path sees one chunk above
    assert prio[0] > prio[4]


@st.composite
def small_problems(draw: st.DrawFn) -> Problem:
    """Up to 5 chunks on up to 3 UAVs: random print and flight times, rests-on DAG, conflicts and tanks."""
    n = draw(st.integers(1, 5))
    k = draw(st.integers(1, 3))
    prints = draw(st.lists(st.integers(1, 20), min_size=n, max_size=n))
    transit = np.array(draw(st.lists(st.integers(0, 3), min_size=n * k, max_size=n * k)), float).reshape(n, k)
    preds = [tuple(i for i in range(j) if draw(st.booleans())) for j in range(n)]
    conflicts = [(i, j) for i in range(n) for j in range(i + 1, n) if draw(st.booleans())]
    caps = draw(st.lists(st.integers(1, n), min_size=k, max_size=k).filter(lambda c: sum(c) >= n))
    p = problem(prints, preds, conflicts, k=k, caps=caps)
    return Problem(p.print_s, transit, p.material_m3, p.capacities_m3, p.preds, p.conflicts)


# found by hypothesis in CI: HiGHS returned 44.000045 for an optimum of 44 (within its MIP gap)
_GAP_CASE = Problem(np.array([16.0, 9.0, 17.0, 9.0]), np.array([[1.0, 1.0], [3.0, 1.0], [1.0, 3.0], [3.0, 1.0]]),
                    np.ones(4), np.array([3.0, 3.0]), ((), (0,), (), (1, 2)),
                    (frozenset({2, 3}), frozenset({3}), frozenset({0}), frozenset({0, 1})))


@settings(max_examples=40, deadline=None)
@given(small_problems())
@example(_GAP_CASE)
def test_every_bound_is_below_the_exact_optimum(p: Problem) -> None:
    """Each bound (and the fractional one in particular) never exceeds the MILP's proven optimum, and
    no heuristic schedule beats that optimum."""
    exact = exact_makespan(p, node_limit=20_000)
    assume(exact is not None and exact.optimal)
    lb = lower_bound(p)
    for name, value in lb.to_json().items():
        assert value <= exact.makespan + 1e-6, name
    # HiGHS proves optimality to its relative MIP gap (1e-4 by default): the MILP's makespan may sit
    # that far above the true optimum, which the list schedule of the same assignment can then reach
    assert list_schedule(p, exact.uav).makespan >= exact.makespan * (1.0 - 1e-4) - 1e-6


def test_fractional_bound_on_a_five_cycle() -> None:
    """Five chunks in a 5-cycle of may-print-together pairs: the fractional colouring needs 5/2 slots
    of 10 (no independent set of 3), so 1 + 25 + 1; the exact optimum is 32 (one slot of 10 more)."""
    near = [(i, j) for i in range(5) for j in range(i + 1, 5) if (j - i) % 5 not in (1, 4)]
    p = problem([10] * 5, [()] * 5, conflicts=near, k=5)
    assert lower_bound(p).fractional_s == pytest.approx(27)
    assert exact_makespan(p).makespan == pytest.approx(32)


def test_fractional_bound_counts_ancestry_as_never_together() -> None:
    """Chunks 0 and 1 do not conflict but 1 rests on 0, and 2 conflicts with both: the independent sets are
    singletons, so all three print one after another although no conflict clique holds more than two."""
    p = problem([10, 10, 10], [(), (0,), ()], conflicts=[(0, 2), (1, 2)], k=3)
    lb = lower_bound(p)
    assert lb.fractional_s == pytest.approx(1 + 30 + 1)
    assert exact_makespan(p).makespan == pytest.approx(32)


def test_heads_rise_with_the_span_of_the_ancestors() -> None:
    """A chunk resting on three pairwise conflicting chunks starts after their serial print, 30 after the
    first flight in: never_together holds the conflicts and the ancestry."""
    p = problem([10, 10, 10, 5], [(), (), (), (0, 1, 2)], conflicts=[(0, 1), (0, 2), (1, 2)], k=4)
    never = never_together(p)
    assert never[3] == {0, 1, 2} and never[0] == {1, 2, 3}
    assert lower_bound(p).fractional_s == pytest.approx(1 + 30 + 5 + 1)


def test_raised_windows_count_the_fractional_span_above() -> None:
    """Chunk 0 carries five chunks in a 5-cycle of may-print-together pairs: a clique of the ring holds two
    (tail 20 + 1 after chunk 0), its fractional span is 25 (tail 25 + 1); chunk 5 waits for chunk 0."""
    near = [(i, j) for i in range(1, 6) for j in range(i + 1, 6) if (j - i) % 5 not in (1, 4)]
    p = problem([10] * 6, [()] + [(0,)] * 5, conflicts=near, k=6)
    w = raised_windows(p)
    assert conflict_priority(p)[0] == pytest.approx(10 + 20 + 1)
    assert w.tail[0] == pytest.approx(25 + 1)
    assert w.head[1:].tolist() == pytest.approx([11] * 5)
    assert lower_bound(p).fractional_s == pytest.approx(1 + 10 + 25 + 1)


@settings(max_examples=30, deadline=None)
@given(small_problems())
def test_windows_made_earlier_give_the_same_bound(p: Problem) -> None:
    """Raised heads and tails never fall below the plain ones, and passing them to the bound changes nothing."""
    head, tail = heads_and_tails(p)
    w = raised_windows(p)
    assert np.all(w.head >= head - 1e-9) and np.all(w.tail >= tail - 1e-9)
    assert lower_bound(p, raised_windows(p)) == lower_bound(p)
