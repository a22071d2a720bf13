"""List scheduling, justification and perturbation, and the sequential schedule on small problems."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.planning.bounds import conflict_priority, lower_bound
from aerial_print_env.planning.problem import Problem
from aerial_print_env.planning.schedule import (
    critical_waits, justified_schedule, list_schedule, order_search, perturbed_schedule, reversed_problem,
    sequential_schedule,
)

from .conftest import problem


def test_chain_makespan() -> None:
    p = problem([10, 20, 30], [(), (0,), (1,)])
    t = list_schedule(p, (0, 1, 0))
    assert t.start.tolist() == [1, 11, 31]
    assert t.makespan == pytest.approx(1 + 60 + 1)
    assert lower_bound(p).critical_path_s == pytest.approx(62)


def test_independent_chunks_run_in_parallel_unless_in_conflict() -> None:
    free = problem([10, 10], [(), ()])
    assert list_schedule(free, (0, 1)).makespan == pytest.approx(12)
    clash = problem([10, 10], [(), ()], conflicts=[(0, 1)])
    t = list_schedule(clash, (0, 1))
    assert t.makespan == pytest.approx(22)
    assert max(t.start) == pytest.approx(11)  # the second UAV flies in during the first print
    assert lower_bound(clash).conflict_s == pytest.approx(22)


def test_one_uav_does_one_job_at_a_time() -> None:
    p = problem([10, 10], [(), ()])
    t = list_schedule(p, (0, 0))
    assert sorted(t.depart.tolist()) == [0, 12]
    assert t.makespan == pytest.approx(24)


def test_gaps_are_filled() -> None:
    """A short independent job fits in the UAV's idle time while it waits for a dependency."""
    p = problem([50, 10, 5], [(), (0,), ()], k=2)
    t = list_schedule(p, (0, 1, 1))
    assert t.end[2] <= t.start[1]
    assert t.makespan == pytest.approx(1 + 50 + 10 + 1)


def test_reversed_problem_mirrors_precedence() -> None:
    p = problem([1, 2, 3], [(), (0,), (0, 1)], conflicts=[(0, 2)])
    r = reversed_problem(p)
    assert r.preds == ((), (0,), (0, 1))  # 2 <- nothing; 1 <- 2; 0 <- 2, 1 (mirrored indices)
    assert r.print_s.tolist() == [3, 2, 1]
    assert r.conflicts[0] == frozenset({2})


def test_sequential_is_one_job_after_another() -> None:
    p = problem([10, 20], [(), (0,)])
    t = sequential_schedule(p, (0, 1))
    assert t.depart.tolist() == [0, 12]
    assert t.makespan == pytest.approx(34)


def test_greedy_assignment_keeps_the_rest_packable() -> None:
    p = problem([10, 10, 10], [(), (), ()], material=[2, 1, 1], caps=[2, 2])

    def fits(rest: list[int], left: np.ndarray) -> bool:
        sizes = sorted(p.material_m3[rest], reverse=True)
        room = sorted(left, reverse=True)
        for s in sizes:  # brute force is enough for three items
            for q in range(len(room)):
                if s <= room[q] + 1e-12:
                    room[q] -= s
                    break
            else:
                return False
        return True

    t = list_schedule(p, None, packable=fits)
    assert p.is_feasible(tuple(t.uav))


@st.composite
def random_problem(draw):
    n = draw(st.integers(1, 9))
    k = draw(st.integers(1, 4))
    print_s = draw(st.lists(st.floats(1, 100), min_size=n, max_size=n))
    preds = [tuple(sorted(draw(st.sets(st.integers(0, i - 1), max_size=2)))) if i else () for i in range(n)]
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    conflicts = draw(st.lists(st.sampled_from(pairs), unique=True)) if pairs else []
    transit = np.array(draw(st.lists(st.floats(0, 10), min_size=n * k, max_size=n * k))).reshape(n, k)
    assignment = tuple(draw(st.lists(st.integers(0, k - 1), min_size=n, max_size=n)))
    p = problem(print_s, preds, conflicts, k=k)
    p = Problem(p.print_s, transit, p.material_m3, p.capacities_m3, p.preds, p.conflicts)
    return p, assignment, conflicts


@settings(max_examples=60, deadline=None)
@given(random_problem())
def test_list_schedule_keeps_every_rule(case) -> None:
    p, a, conflicts = case
    plain = list_schedule(p, a)
    better = perturbed_schedule(p, a, passes=3, seed=1, bases=(conflict_priority(p),))
    assert better.makespan <= justified_schedule(p, a).makespan + 1e-9 <= plain.makespan + 1e-9
    searched = order_search(p, a, better, evaluations=20, seed=2)
    assert searched.makespan <= better.makespan + 1e-9
    for t in (plain, better, searched, sequential_schedule(p, a)):
        assert t.uav.tolist() == list(a)
        for i in range(p.n):
            assert t.depart[i] >= -1e-9
            assert t.start[i] == pytest.approx(t.depart[i] + p.transit_s[i, a[i]])
            assert t.end[i] == pytest.approx(t.start[i] + p.print_s[i])
            assert all(t.start[i] >= t.end[j] - 1e-9 for j in p.preds[i])
        for i in range(p.n):
            for j in range(i + 1, p.n):
                if a[i] == a[j]:
                    assert t.ret[i] <= t.depart[j] + 1e-9 or t.ret[j] <= t.depart[i] + 1e-9
        for i, j in conflicts:
            assert t.end[i] <= t.start[j] + 1e-9 or t.end[j] <= t.start[i] + 1e-9
        assert lower_bound(p).value <= t.makespan + 1e-6


def test_order_search_finds_the_better_order() -> None:
    """Short chunks 0 and 1 conflict with the long chunk 2 that carries chunk 3: printing 0 and 1 first
    delays the chain 2 -> 3 (62 s); the search puts 2 first and prints 0 and 1 beside 3 (52 s)."""
    p = problem([10, 10, 30, 20], [(), (), (), (2,)], conflicts=[(0, 2), (1, 2)], k=4)
    a = (0, 1, 2, 3)
    bad = list_schedule(p, a, priority=np.array([4.0, 3.0, 1.0, 2.0]))
    assert bad.makespan == pytest.approx(62)
    found = order_search(p, a, bad, evaluations=200, seed=0)
    assert found.makespan == pytest.approx(52) == pytest.approx(lower_bound(p).value)
    assert order_search(p, a, bad, evaluations=0, seed=0).makespan == pytest.approx(62)


def _bottleneck_behind_fillers() -> tuple[Problem, object]:
    """Five short fillers (0..4, 10 s each, apart from one another) all conflict with chunk 5, the foot of
    the chain 5 -> 6 -> 7 (the bottleneck: 30 s of print in a row). Decoded fillers first, the chain
    waits 10 s for them (42 s, flights of 1 s included); started first, the fillers print beside 6 (32 s)."""
    p = problem([10] * 8, [(), (), (), (), (), (), (5,), (6,)], conflicts=[(f, 5) for f in range(5)], k=8)
    fillers_first = list_schedule(p, None, priority=np.array([8.0, 7, 6, 5, 4, 3, 2, 1]))
    return p, fillers_first


def test_critical_waits_name_the_blockers_on_the_longest_chain() -> None:
    """The chain 5 -> 6 -> 7 ends last, and 5 waits for all five fillers."""
    p, t = _bottleneck_behind_fillers()
    assert t.makespan == pytest.approx(42)
    assert critical_waits(p, t) == [((0, 1, 2, 3, 4), 5)]
    assert critical_waits(p, list_schedule(p, None)) == []  # by critical path, 5 starts at once


def test_critical_moves_reach_a_bottleneck_far_down_the_order() -> None:
    """Moves of one place (window 1) need five accepted moves to bring chunk 5 before the fillers; one
    critical move (5 just before the first filler in the order) puts it there, whatever the window."""
    p, bad = _bottleneck_behind_fillers()
    for seed in range(5):
        plain = order_search(p, None, bad, evaluations=10, seed=seed, window=1)
        assert plain.makespan == pytest.approx(42)
        critical = order_search(p, None, bad, evaluations=10, seed=seed, window=1, critical_share=1.0)
        assert critical.makespan == pytest.approx(32) == pytest.approx(lower_bound(p).value)


@settings(max_examples=40, deadline=None)
@given(random_problem(), st.floats(0, 50), st.integers(0, 3), st.sampled_from([0.0, 0.5, 1.0]))
def test_order_search_with_free_uavs_and_annealing_keeps_every_rule(case, temperature, window, share) -> None:
    """The order search that picks UAVs as it decodes, with annealing, a move window and critical-arc
    moves: every rule holds (tanks included), the result is never worse than its start, and the same
    seed repeats it."""
    p, a, conflicts = case
    p = Problem(p.print_s, p.transit_s, p.material_m3, np.full(p.k, float(p.n)), p.preds, p.conflicts)
    start = list_schedule(p, a)
    found = order_search(p, None, start, 30, 3, temperature_s=temperature, window=window, critical_share=share)
    again = order_search(p, None, start, 30, 3, temperature_s=temperature, window=window, critical_share=share)
    assert found.makespan <= start.makespan + 1e-9
    assert found.start.tolist() == again.start.tolist() and found.uav.tolist() == again.uav.tolist()
    assert p.is_feasible(tuple(found.uav))
    for i in range(p.n):
        assert found.start[i] == pytest.approx(found.depart[i] + p.transit_s[i, found.uav[i]])
        assert found.end[i] == pytest.approx(found.start[i] + p.print_s[i])
        assert all(found.start[i] >= found.end[j] - 1e-9 for j in p.preds[i])
        for j in range(i + 1, p.n):
            if found.uav[i] == found.uav[j]:
                assert found.ret[i] <= found.depart[j] + 1e-9 or found.ret[j] <= found.depart[i] + 1e-9
    for i, j in conflicts:
        assert found.end[i] <= found.start[j] + 1e-9 or found.end[j] <= found.start[i] + 1e-9
    assert lower_bound(p).value <= found.makespan + 1e-6


def test_free_uavs_take_the_nearest_free_one() -> None:
    """Two chunks at once: each goes to the UAV whose pad is nearest among those free."""
    p = problem([10, 10], [(), ()], k=3)
    p = Problem(p.print_s, np.array([[3.0, 1.0, 2.0], [3.0, 1.0, 2.0]]), p.material_m3, p.capacities_m3,
                p.preds, p.conflicts)
    t = list_schedule(p, None)
    assert sorted(t.uav.tolist()) == [1, 2]
    assert t.makespan == pytest.approx(2 + 10 + 2)
