"""Material-feasible assignments from the exact packer, improved by local search on the makespan."""

from __future__ import annotations

import numpy as np
import pytest

from aerial_print_env.planning import PlanningError
from aerial_print_env.planning.assignment import PackLimit, exact_assignment, improve, packable, quick_packable
from aerial_print_env.planning.problem import Problem
from aerial_print_env.planning.schedule import list_schedule


LIMIT = PackLimit(nodes=10_000)


def independent(n: int, k: int, material: float, cap: float) -> Problem:
    return Problem(np.full(n, 100.0), np.ones((n, k)), np.full(n, material), np.full(k, cap),
                   tuple(() for _ in range(n)), tuple(frozenset() for _ in range(n)))


def test_exact_assignment_respects_material() -> None:
    p = independent(6, 3, 1.0, 2.0)
    a = exact_assignment(p, LIMIT)
    assert p.is_feasible(a)
    assert max(np.bincount(a, minlength=3)) == 2


def test_no_assignment_names_the_figures() -> None:
    with pytest.raises(PlanningError, match=r"cannot be shared among UAVs carrying 2000\.000, 2000\.000 L"):
        exact_assignment(independent(5, 2, 1.0, 2.0), LIMIT)


def test_packable_check() -> None:
    p = independent(3, 2, 1.0, 2.0)
    check = packable(p, LIMIT)
    assert check([0, 1], np.array([1.0, 1.0]))
    assert not check([0, 1, 2], np.array([2.0, 0.5]))


def test_quick_packable_agrees_with_the_exact_check() -> None:
    """The counting shortcut only ever answers yes where the chunks do pack; otherwise the exact check."""
    rng = np.random.default_rng(0)
    for _ in range(200):
        n, k = int(rng.integers(1, 7)), int(rng.integers(1, 4))
        p = Problem(np.ones(n), np.ones((n, k)), rng.uniform(0.2, 1.0, n), np.full(k, 2.0),
                    tuple(() for _ in range(n)), tuple(frozenset() for _ in range(n)))
        rest = [i for i in range(n) if rng.random() < 0.8]
        left = rng.uniform(0.0, 2.0, k)
        assert quick_packable(p, LIMIT)(rest, left) == packable(p, LIMIT)(rest, left)


def test_local_search_spreads_work_over_the_fleet() -> None:
    """First-fit piles all chunks on one UAV; the search shortens the schedule, keeping material."""
    p = independent(4, 2, 1.0, 10.0)
    start = exact_assignment(p, LIMIT)
    assert len(set(start)) == 1

    def objective(a: tuple[int, ...]) -> tuple[float, float]:
        t = list_schedule(p, a)
        return t.makespan, float(t.end.sum())

    best, score, evals = improve(p, objective, [start], max_evaluations=500)
    assert p.is_feasible(best)
    assert score[0] == pytest.approx(2 * 102)
    assert score[0] < objective(start)[0]
    assert 0 < evals <= 500


def test_local_search_never_leaves_the_feasible_set() -> None:
    p = Problem(np.array([50.0, 40, 30, 20, 10]), np.ones((5, 3)), np.array([3.0, 2, 2, 1, 1]),
                np.array([3.0, 3.0, 3.0]), tuple(() for _ in range(5)), tuple(frozenset() for _ in range(5)))
    seen = []

    def objective(a: tuple[int, ...]) -> tuple[float, float]:
        seen.append(a)
        return list_schedule(p, a).makespan, 0.0

    best, _, _ = improve(p, objective, [exact_assignment(p, LIMIT)], max_evaluations=1000)
    assert all(p.is_feasible(a) for a in seen)
    assert p.is_feasible(best)


def test_infeasible_starts_are_refused() -> None:
    p = independent(2, 2, 1.0, 1.0)
    with pytest.raises(PlanningError, match="no feasible start"):
        improve(p, lambda a: (0.0, 0.0), [(0, 0)], 10, 1.0)


def test_a_time_cap_is_opt_in_and_checked() -> None:
    """Without a time cap the search never reads the clock's verdict; a negative cap is refused by name."""
    p = independent(4, 2, 1.0, 10.0)

    def objective(a: tuple[int, ...]) -> tuple[float, float]:
        return list_schedule(p, a).makespan, 0.0

    with pytest.raises(PlanningError, match=r"time_limit_s must be >= 0 \(0: off\), got -1"):
        improve(p, objective, [exact_assignment(p, LIMIT)], max_evaluations=10, time_limit_s=-1.0)
    capped = improve(p, objective, [exact_assignment(p, LIMIT)], max_evaluations=500, time_limit_s=1e-12)
    free = improve(p, objective, [exact_assignment(p, LIMIT)], max_evaluations=500)
    assert capped[2] < free[2]  # the opt-in cap stops the search at once; the default runs to its count


def test_pack_limit_counts_nodes_by_default() -> None:
    """The default PackLimit bounds the exact packing by nodes: an instance first fit cannot settle and one
    node cannot decide is refused, however fast the machine."""
    p = Problem(np.ones(6), np.ones((6, 2)), np.array([4.0, 3, 3, 2, 2, 2]), np.full(2, 8.0),
                tuple(() for _ in range(6)), tuple(frozenset() for _ in range(6)))
    with pytest.raises(PlanningError, match="undecided after 1 search nodes"):
        exact_assignment(p, PackLimit(nodes=1))
    assert p.is_feasible(exact_assignment(p, LIMIT))
