import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.geometry import binpack
from aerial_print_env.geometry.binpack import first_fit_decreasing, lower_bound_bins, pack


def _fits(sizes, caps, assign):
    load = np.zeros(len(caps))
    for s, j in zip(sizes, assign):
        load[j] += s
    return bool(np.all(load <= np.asarray(caps) + 1e-9))


def _brute(sizes, caps):
    return any(_fits(sizes, caps, a) for a in itertools.product(range(len(caps)), repeat=len(sizes)))


def test_exact_beats_first_fit_decreasing():
    sizes, caps = [4, 3, 3, 2, 2, 2], [8, 8]
    assert first_fit_decreasing(sizes, caps) is None
    a = pack(sizes, caps)
    assert a is not None and _fits(sizes, caps, a)


def test_infeasible_and_trivial():
    assert pack([5, 5, 4], [7, 7]) is None
    assert pack([9], [8, 8]) is None
    assert pack([], [1.0]) == ()


def test_paper_fleet():
    sizes = [3.6] * 7
    a = pack(sizes, [4.0] * 8)
    assert len(set(a)) == 7
    assert lower_bound_bins(25.24, [4.0] * 8) == 7


def test_milp_agrees():
    s, c = np.array([4, 3, 3, 2, 2, 2.0]), np.array([8, 8.0])
    a = binpack._milp(s, c, 1e-9, 5.0)
    assert a is not None and _fits(s, c, a)
    assert binpack._milp(np.array([5, 5, 4.0]), np.array([7, 7.0]), 1e-9, 5.0) is None


def test_bad_input():
    with pytest.raises(ValueError, match="sizes"):
        pack([-1.0], [1.0])
    with pytest.raises(ValueError, match="capacit"):
        pack([1.0], [])


@settings(max_examples=150, deadline=None)
@given(
    sizes=st.lists(st.integers(1, 12), min_size=1, max_size=7),
    caps=st.lists(st.integers(1, 20), min_size=1, max_size=3),
)
def test_pack_matches_brute_force(sizes, caps):
    a = pack(sizes, caps)
    assert (a is not None) == _brute(sizes, caps)
    if a is not None:
        assert len(a) == len(sizes) and _fits(sizes, caps, a)
    f = first_fit_decreasing(sizes, caps)
    if f is not None:
        assert _fits(sizes, caps, f) and a is not None


def test_node_limit_is_a_count_not_seconds():
    """With node_limit the answer never depends on the machine's speed: decided, or undecided, the same way."""
    sizes, caps = [4, 3, 3, 2, 2, 2], [8, 8]
    a = pack(sizes, caps, node_limit=10_000)
    assert a is not None and _fits(sizes, caps, a)
    assert pack([5, 5, 5], [8, 8], node_limit=10_000) is None
    with pytest.raises(binpack.BinPackingTimeout, match="after 1 search nodes"):
        pack(sizes, caps, node_limit=1)  # first fit decreasing fails here, so the exact search must run
    with pytest.raises(ValueError, match="node_limit must be >= 1"):
        pack(sizes, caps, node_limit=0)


def test_default_bound_is_nodes_and_time_is_opt_in(monkeypatch):
    """With no limit given the exact search counts nodes: a clock that leaps an hour per reading changes
    nothing. A negative opt-in time_limit_s is refused by name."""
    sizes, caps = [4, 3, 3, 2, 2, 2], [8, 8]
    expected = pack(sizes, caps)
    clock = iter(range(0, 10**9, 3600))
    monkeypatch.setattr(binpack.time, "monotonic", lambda: float(next(clock)))
    assert pack(sizes, caps) == expected
    assert binpack.DEFAULT_NODE_LIMIT > 0
    with pytest.raises(ValueError, match=r"time_limit_s must be >= 0 \(0: off\)"):
        pack(sizes, caps, time_limit_s=-1.0)
