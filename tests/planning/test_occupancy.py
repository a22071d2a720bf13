"""Chunks printing at once: the step function of a schedule, and the concurrent print's schedule."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.planning.occupancy import occupancy
from aerial_print_env.planning.taskgraph import Schedule, Slot


def _schedule(spans: list[tuple[float, float]]) -> Schedule:
    return Schedule("parallel", tuple(Slot(i, i, max(0.0, a - 1.0), a, b, b + 1.0) for i, (a, b) in enumerate(spans)))


def test_two_waves_and_a_straggler():
    occ = occupancy(_schedule([(0, 10), (0, 10), (10, 20), (10, 20), (15, 30)]))
    assert occ.most == 3  # 10-20, 20-... two, and the straggler from 15 to 20
    assert occ.print_time_s == pytest.approx(30.0)
    assert occ.time_at_least(2) == pytest.approx(20.0)
    assert occ.time_at_least(3) == pytest.approx(5.0)
    assert occ.share_at_least(2) == pytest.approx(20.0 / 30.0)
    assert occ.counts[-1] == 0
    assert "at most 3 chunks" in occ.summary(2)


def test_back_to_back_prints_are_one_step():
    occ = occupancy(_schedule([(0, 10), (10, 20)]))
    assert occ.most == 1 and occ.time_at_least(2) == 0.0 and occ.print_time_s == pytest.approx(20.0)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 100), st.floats(0.1, 50)), min_size=1, max_size=12))
def test_time_at_least_one_is_the_union_and_the_sum_is_the_work(spans):
    slots = [(a, a + d) for a, d in spans]
    occ = occupancy(_schedule(slots))
    work = sum(b - a for a, b in slots)  # sum over k of time with >= k printing = total print work
    # (events closer than 1e-6 s x max(1, t) are one step: that much per event may move)
    tol = 2e-6 * len(slots) * max(1.0, max(b for _, b in slots))
    assert sum(occ.time_at_least(k) for k in range(1, len(slots) + 1)) == pytest.approx(work, abs=tol)
    assert occ.most <= len(slots)
    assert occ.print_time_s <= max(b for _, b in slots) - min(a for a, _ in slots) + tol


def test_ring_config_prints_four_chunks_at_once_for_most_of_the_print():
    """The concurrent print (configs/ring.yaml): chunked and scheduled with estimated print times
    (no slicing: a few seconds), four chunks print at once for at least 90 % of the print time."""
    from aerial_print_env.config import load_config
    from aerial_print_env.geometry import chunk_mesh
    from aerial_print_env.geometry.builtins import builtin_mesh
    from aerial_print_env.planning import build_task_graph

    cfg = load_config("ring")
    plan = chunk_mesh(builtin_mesh("ring"), cfg)
    tg = build_task_graph(plan, cfg)
    occ = occupancy(tg.schedule)
    assert occ.most >= 4
    assert occ.share_at_least(4) >= 0.9, occ.summary(4)
    assert tg.sequential_makespan_s / tg.makespan_s > 3.0
