"""The mission logic alone (no physics): phases, dependencies, conflicts, abandonment."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.envs.assets import build_assets
from aerial_print_env.sim.mission import ChunkState, Mission, Phase
from aerial_print_env.sim.references import TrackPool

from .conftest import small_config


def mission(plan, tmp_path, graph_edit=None) -> Mission:
    cfg = small_config(env={"cache_dir": str(tmp_path)})
    a = build_assets(cfg, plan)
    graph = a.graph if graph_edit is None else graph_edit(a.graph)
    ids = [t.id for t in graph.tasks]
    pool = TrackPool([a.tracks[c] for c in ids])
    return Mission(cfg, graph, pool, dict(zip(ids, pool.offsets)), a.tracks, 0.01)


def play(m: Mission, until_s: float, dt: float = 0.02) -> list:
    events, tick = [], 0
    while tick * 0.01 < until_s and not m.all_done:
        tick += 2
        events += [(tick * 0.01, *e) for e in m.update(tick, tick * 0.01)]
    return events


def test_phases_in_order_and_dependency_respected(plan, tmp_path) -> None:
    m = mission(plan, tmp_path)
    ev = play(m, 500.0)
    assert m.all_done and all(log.state == ChunkState.DONE for log in m.log.values())
    kinds = [e[2] for e in ev if e[1] == 0]
    assert kinds == ["takeoff", "hold", "approach", "print", "printed", "done", "docked", "finished"]
    start1 = next(t for t, u, k, c in ev if k == "approach" and c == 1)
    done0 = next(t for t, u, k, c in ev if k == "done" and c == 0)
    assert start1 >= done0  # chunk 1 rests on chunk 0
    assert m.log[1].start_s > m.log[0].done_s


def test_conflicting_chunks_never_overlap(plan, tmp_path) -> None:
    # no dependency, but a conflict: still one after the other, in schedule order
    m = mission(plan, tmp_path, lambda g: replace(g, edges=(), conflicts=((0, 1),)))
    m.dag.remove_edges_from(list(m.dag.edges))
    play(m, 500.0)
    a, b = sorted(m.log.values(), key=lambda log: log.claim_s)
    assert b.claim_s >= a.done_s


def test_cruise_altitudes_are_staggered(plan, tmp_path) -> None:
    m = mission(plan, tmp_path)
    gap = np.diff(m.cruise_z)
    arm = m.cfg.fleet.arm
    assert np.all(gap > arm.length_to_joint + arm.length_to_nozzle)


def test_failure_abandons_dependants(plan, tmp_path) -> None:
    m = mission(plan, tmp_path)
    play(m, 5.0)
    lost = m.fail(0)
    assert set(lost) == {0, 1}
    assert m.phase[0] == Phase.FAILED
    play(m, 300.0)
    assert m.phase[1] == Phase.FINISHED


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2 ** 32 - 1))
def test_the_compiled_due_test_is_the_python_one(seed: int) -> None:
    """``any_due`` (the early return of ``Mission.update``) says yes exactly when the per-UAV rule does."""
    from aerial_print_env.sim.mission import any_due

    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 10))
    phase = rng.integers(0, len(Phase), n).astype(np.int64)
    start, length = rng.integers(0, 50, n).astype(np.int64), rng.integers(1, 30, n).astype(np.int64)
    wake = rng.uniform(0.0, 2.0, n)
    tick, t = int(rng.integers(0, 80)), float(rng.uniform(0.0, 2.0))
    rule = any(t + 1e-9 >= wake[u] if phase[u] == Phase.DOCKED else (
        phase[u] not in (Phase.FINISHED, Phase.FAILED) and (tick - start[u] >= length[u] - 1 or phase[u] == Phase.HOLD))
        for u in range(n))
    assert any_due(phase, start, length, wake, tick, t) == rule
