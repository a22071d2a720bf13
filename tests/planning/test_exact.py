"""The exact MILP on small problems with known optima, and against the list scheduler."""

from __future__ import annotations

import pytest

from aerial_print_env.planning.exact import exact_makespan
from aerial_print_env.planning.schedule import list_schedule

from .conftest import problem


def test_chain_and_one_uav() -> None:
    chain = exact_makespan(problem([10, 20, 30], [(), (0,), (1,)]))
    assert chain.optimal and chain.makespan == pytest.approx(1 + 60 + 1)
    one = exact_makespan(problem([10, 10], [(), ()], k=1))
    assert one.makespan == pytest.approx(24)  # fly in, print, fly back, twice
    assert sorted(one.start) == pytest.approx([1, 13])


def test_conflicts_and_tanks() -> None:
    """Two conflicting chunks print one after the other; two UAVs of one chunk's material each must share."""
    clash = exact_makespan(problem([10, 10], [(), ()], conflicts=[(0, 1)]))
    assert clash.makespan == pytest.approx(22)
    tanks = exact_makespan(problem([10, 10, 10], [(), (), ()], k=2, caps=[2, 1]))
    assert tanks.makespan == pytest.approx(24)  # the two-chunk UAV flies twice
    assert sorted(tanks.uav).count(0) == 2


def test_fixed_assignment_is_kept_and_never_beats_the_free_one() -> None:
    p = problem([10, 5, 5, 20], [(), (0,), (0,), ()], conflicts=[(1, 2)], k=2)
    free = exact_makespan(p)
    fixed = exact_makespan(p, assignment=(0, 0, 0, 0))
    assert fixed.uav == (0, 0, 0, 0)
    assert free.makespan <= fixed.makespan + 1e-9
    assert list_schedule(p, free.uav).makespan >= free.makespan - 1e-9
