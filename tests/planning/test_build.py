"""build_task_graph end to end on hand-built plans: every rule holds, parallel beats sequential."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.config import load_config
from aerial_print_env.planning import PlanningError, build_task_graph, violations
from aerial_print_env.slicing.toolpath import Toolpath

from .conftest import assert_valid_schedule, block_row, slab_stack, tower_grid


def cfg(count: int, cap_l: float, **schedule: object):
    """``count`` UAVs of ``cap_l`` litres of foam (a light material: tanks up to ~280 L still fly)."""
    fleet = {"count": count, "capacity_l": [cap_l], "pad_radius": 6.0, "extruder": {"material": "pu_foam"}}
    return load_config(overrides={"fleet": fleet, "schedule": dict(schedule)})


def test_far_apart_towers_print_in_parallel() -> None:
    plan = tower_grid(3, 3, 2, spacing=3.0)
    tg = build_task_graph(plan, cfg(9, 4.0))
    assert_valid_schedule(tg)
    assert_valid_schedule(tg, tg.sequential)
    assert violations(tg) == [] and violations(tg, tg.sequential) == []
    assert tg.conflicts == tuple((a, a + 9) for a in range(9))  # only a tower's own blocks are too close
    assert tg.sequential_makespan_s / tg.makespan_s > 5
    assert tg.lower_bound_s <= tg.makespan_s <= 1.05 * tg.lower_bound_s


def test_close_blocks_cannot_overlap_their_prints() -> None:
    tg = build_task_graph(block_row(4), cfg(4, 4.0))
    assert tg.edges == ()
    assert len(tg.conflicts) == 6  # 0.1 m blocks: every pair is closer than the separation
    assert_valid_schedule(tg)
    prints = sorted((s.start_s, s.end_s) for s in tg.schedule.slots)
    assert all(b[0] >= a[1] - 1e-9 for a, b in zip(prints, prints[1:]))
    assert tg.makespan_s <= tg.sequential_makespan_s
    assert tg.makespan_s == pytest.approx(tg.bound.conflict_s, rel=0.05)


def test_stack_runs_as_a_chain() -> None:
    tg = build_task_graph(slab_stack(4), cfg(4, 4.0))
    assert tg.edges == ((0, 1), (1, 2), (2, 3))
    assert [t.depends_on for t in tg.tasks] == [(), (0,), (1,), (2,)]
    assert_valid_schedule(tg)
    ends = [tg.end_s[i] for i in range(4)]
    assert ends == sorted(ends)


def test_several_chunks_per_uav_within_material() -> None:
    plan = tower_grid(2, 2, 3, spacing=3.0)  # twelve 2 L chunks on three 10 L UAVs
    tg = build_task_graph(plan, cfg(3, 10.0))
    assert_valid_schedule(tg)
    used = np.zeros(3)
    for t in tg.tasks:
        used[tg.assignment[t.id]] += t.material_m3
    assert np.all(used <= 10e-3 + 1e-12)
    assert max(np.bincount(list(tg.assignment.values()))) >= 4


def test_material_factor_and_too_small_fleet() -> None:
    plan = tower_grid(2, 1, 1, spacing=3.0)  # two 2 L chunks
    with pytest.raises(PlanningError, match="cannot be shared"):
        build_task_graph(plan, load_config(overrides={"fleet": {"count": 1, "capacity_l": [3.0]}}))
    tg = build_task_graph(plan, load_config(overrides={"fleet": {"count": 2, "capacity_l": [3.0]},
                                                        "search": {"material_factor": 1.4}}))
    assert all(t.material_m3 == pytest.approx(1.4 * t.volume_m3) for t in tg.tasks)


def test_sequential_mode_is_the_papers_order() -> None:
    plan = tower_grid(2, 2, 2, spacing=3.0)
    tg = build_task_graph(plan, cfg(8, 4.0, mode="sequential"))
    assert tg.mode == "sequential"
    assert tg.makespan_s == pytest.approx(tg.sequential_makespan_s)
    order = [s.chunk_id for s in sorted(tg.schedule.slots, key=lambda s: s.start_s)]
    assert order == [t.id for t in sorted(tg.tasks, key=lambda t: t.order)]
    assert_valid_schedule(tg)


def _line_toolpath(length: float, feed: float) -> Toolpath:
    return Toolpath(np.zeros((1, 3)), np.array([[length, 0, 0]]), np.array([1e-6]), np.array([feed]),
                    np.zeros(1, int), np.ones(1, np.int8), np.array([[0.0, 0, 1]]))


def test_toolpath_durations() -> None:
    plan = slab_stack(2)
    tg = build_task_graph(plan, cfg(2, 4.0), toolpaths={0: _line_toolpath(3.0, 0.1), 1: _line_toolpath(1.0, 0.1)})
    assert tg.durations == "toolpath"
    assert [t.print_s for t in tg.tasks] == pytest.approx([30.0, 10.0])
    with pytest.raises(PlanningError, match=r"not for chunks \[1\]"):
        build_task_graph(plan, cfg(2, 4.0), toolpaths={0: _line_toolpath(1.0, 0.1)})


def test_same_input_same_schedule() -> None:
    plan = tower_grid(3, 2, 2, spacing=1.2)
    a, b = build_task_graph(plan, cfg(4, 6.0)), build_task_graph(plan, cfg(4, 6.0))
    assert a.to_json() == b.to_json()


def test_a_slow_machine_gets_the_same_schedule(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every default bound is a count: with the clock made to leap an hour at each reading (a machine
    slower than any real one), the same plan gets the identical schedule, tight tanks (exact packing
    and its checks while the UAVs are picked) and the order search with free UAVs included."""
    import time

    plan = tower_grid(3, 2, 2, spacing=1.2)
    need = sum(c.volume_m3 for c in plan.chunks) * 1e3
    config = cfg(3, need / 3 * 1.02, search_evaluations=60, priority_passes=10, order_evaluations=60,
                 order_uavs="free")
    normal = build_task_graph(plan, config)
    for name in ("monotonic", "perf_counter", "time"):
        real = getattr(time, name)
        leaps = iter(range(1, 10**9))
        monkeypatch.setattr(time, name, lambda real=real, leaps=leaps: real() + 3600.0 * next(leaps))
    slowed = build_task_graph(plan, config)
    assert slowed.to_json() == normal.to_json()
    assert normal.evaluations > 1  # the assignment search ran past its first schedule


@settings(max_examples=10, deadline=None)
@given(st.integers(1, 3), st.integers(1, 3), st.integers(1, 3), st.floats(0.3, 3.0), st.integers(1, 6))
def test_random_tower_grids_keep_every_rule(nx_: int, ny: int, levels: int, spacing: float, uavs: int) -> None:
    plan = tower_grid(nx_, ny, levels, spacing)
    need = sum(c.volume_m3 for c in plan.chunks) * 1e3
    tg = build_task_graph(plan, cfg(uavs, max(2.0, need / uavs) + 2.0, search_evaluations=200))
    assert_valid_schedule(tg)
    assert_valid_schedule(tg, tg.sequential)
    assert tg.lower_bound_s <= tg.makespan_s + 1e-6
    assert tg.makespan_s <= tg.sequential_makespan_s + 1e-6


def test_ignoring_the_separation_lets_close_chunks_overlap() -> None:
    plan = block_row(4)
    safe = build_task_graph(plan, cfg(4, 4.0))
    free = build_task_graph(plan, cfg(4, 4.0, ignore_separation=True))
    assert free.conflicts == ()
    assert_valid_schedule(free)
    assert free.makespan_s < safe.makespan_s / 3


def test_order_restarts_keep_the_best_and_stay_reproducible() -> None:
    """More order searches (seeds 0, 1, 2) never give a longer schedule than one, and the same again."""
    plan = tower_grid(3, 2, 2, spacing=1.2)
    quick = {"order_evaluations": 40, "search_evaluations": 20, "priority_passes": 10}
    one = build_task_graph(plan, cfg(6, 6.0, **quick))
    three = build_task_graph(plan, cfg(6, 6.0, **quick, order_restarts=3))
    again = build_task_graph(plan, cfg(6, 6.0, **quick, order_restarts=3))
    assert_valid_schedule(three)
    assert three.makespan_s <= one.makespan_s + 1e-9
    assert three.to_json() == again.to_json()


def test_order_restarts_are_validated() -> None:
    from aerial_print_env.config import ConfigError

    with pytest.raises(ConfigError, match="'schedule.order_restarts' must be >= 1, got 0"):
        cfg(2, 4.0, order_restarts=0)


def test_flown_print_times_when_asked() -> None:
    plan = slab_stack(2)
    paths = {0: _line_toolpath(3.0, 0.1), 1: _line_toolpath(1.0, 0.1)}
    tg = build_task_graph(plan, cfg(2, 4.0, print_time="flown"), toolpaths=paths)
    assert tg.durations == "flown"
    assert tg.tasks[0].print_s > 30.0 and tg.tasks[1].print_s > 10.0
    assert_valid_schedule(tg)
