"""The parallel schedule generation scheme: every rule kept, the heaviest compatible set started."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.planning.assignment import PackLimit, packable
from aerial_print_env.planning.bounds import conflict_priority, lower_bound
from aerial_print_env.planning.parallel_sgs import parallel_schedule, randomised_parallel
from aerial_print_env.planning.problem import Problem
from aerial_print_env.planning.schedule import Timing, list_schedule

from .conftest import problem
from .test_schedule import random_problem


def _assert_valid(p: Problem, t: Timing, conflicts) -> None:
    assert p.is_feasible(tuple(t.uav))
    assert np.all(t.depart >= -1e-9)
    for i in range(p.n):
        assert t.start[i] == pytest.approx(t.depart[i] + p.transit_s[i, t.uav[i]])
        assert t.end[i] == pytest.approx(t.start[i] + p.print_s[i])
        assert t.ret[i] == pytest.approx(t.end[i] + p.transit_s[i, t.uav[i]])
        assert all(t.start[i] >= t.end[j] - 1e-9 for j in p.preds[i])
        for j in range(i + 1, p.n):
            if t.uav[i] == t.uav[j]:
                assert t.ret[i] <= t.depart[j] + 1e-9 or t.ret[j] <= t.depart[i] + 1e-9
    for i, j in conflicts:
        assert t.end[i] <= t.start[j] + 1e-9 or t.end[j] <= t.start[i] + 1e-9
    assert lower_bound(p).value <= t.makespan + 1e-6


@settings(max_examples=40, deadline=None)
@given(random_problem(), st.booleans(), st.integers(0, 5))
def test_parallel_scheme_keeps_every_rule(case, tight, seed) -> None:
    """Dependencies, conflicts, one job per UAV, flights from the pad, and the tanks (tight ones too: each
    UAV carries exactly its share, kept packable while chunks start); seeded, so repeatable."""
    p, _, conflicts = case
    caps = np.full(p.k, float(-(-p.n // p.k))) if tight else np.full(p.k, float(p.n))
    p = Problem(p.print_s, p.transit_s, np.ones(p.n), caps, p.preds, p.conflicts)
    check = packable(p, PackLimit(10_000))
    t = randomised_parallel(p, conflict_priority(p), 4, seed, packable=check)
    assert t is not None
    _assert_valid(p, t, conflicts)
    again = randomised_parallel(p, conflict_priority(p), 4, seed, packable=check)
    assert t.start.tolist() == again.start.tolist() and t.uav.tolist() == again.uav.tolist()


def test_heaviest_compatible_set_beats_the_greedy_order() -> None:
    """Chunk 0 conflicts with 1 and 2, which may print together and carry 3 and 4. By priority 0 first,
    the serial list scheduler prints 0, then 1 and 2, then 3 and 4 (three rounds); the parallel scheme
    starts the heavier pair 1, 2 first and prints 0 beside 3 and 4 (two rounds)."""
    p = problem([10, 10, 10, 10, 10], [(), (), (), (1,), (2,)], conflicts=[(0, 1), (0, 2)], k=5)
    prio = np.array([5.0, 4, 3, 2, 1])
    assert list_schedule(p, None, prio).makespan == pytest.approx(1 + 30 + 1)
    t = parallel_schedule(p, 1e6 * (1 + prio / prio.max()))
    assert t.makespan == pytest.approx(1 + 20 + 1)
    _assert_valid(p, t, [(0, 1), (0, 2)])


def test_a_uav_with_room_is_awaited_when_the_nearest_is_empty() -> None:
    """The next event for a ready chunk is when a UAV with room for it can reach it, not the nearest UAV:
    here UAV 0 (empty after two chunks) is back first, and UAV 1 must be waited for."""
    p = problem([1, 1, 1, 4], [(), (), (), ()], k=2, transit=0.0, caps=[2.0, 2.0])
    t = parallel_schedule(p, np.array([4e6, 3e6, 2e6, 1e6]))
    assert sorted(np.bincount(t.uav, minlength=2).tolist()) == [2, 2]


def test_stranded_tanks_are_reported() -> None:
    """Without the packable check the nearest UAV with room may strand a big chunk: no UAV can start it."""
    p = problem([10, 10], [(), ()], k=2, material=[1.0, 2.0], caps=[2.0, 1.0])
    p = Problem(p.print_s, np.array([[1.0, 2.0], [2.0, 1.0]]), p.material_m3, p.capacities_m3, p.preds,
                p.conflicts)
    with pytest.raises(ValueError, match="1 chunks can never start"):
        parallel_schedule(p, np.array([2e6, 1e6]))
    t = parallel_schedule(p, np.array([2e6, 1e6]), packable(p, PackLimit(1000)))
    assert t.uav.tolist() == [1, 0]
    assert randomised_parallel(p, np.ones(2), 0, 0) is None
