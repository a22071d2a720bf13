"""Lower bounds: critical path, work per UAV, and the one-machine bound over conflicting chunks."""

from __future__ import annotations

import pytest

from aerial_print_env.planning.bounds import (
    conflict_priority, heads_and_tails, independence_number, lower_bound,
)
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
