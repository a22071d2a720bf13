"""The mission logic alone (no physics): phases, dependencies, conflicts, abandonment."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import trimesh

from aerial_print_env.envs.assets import build_assets
from aerial_print_env.geometry.plan import BSPNode, Chunk, ChunkPlan, Plane
from aerial_print_env.sim.mission import ChunkState, Mission, Phase
from aerial_print_env.sim.references import TrackPool

from .conftest import small_config


def mission(plan, tmp_path, graph_edit=None) -> Mission:
    cfg = small_config(env={"cache_dir": str(tmp_path)})
    a = build_assets(cfg, plan)
    graph = a.graph if graph_edit is None else graph_edit(a.graph)
    return Mission(cfg, graph, TrackPool(), a.tracks, 0.01)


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


def levels_flown(m: Mission, until_s: float) -> list[tuple[int, int]]:
    """Play ``m`` and check at every step that the airborne UAVs hold distinct cruise levels, the
    lowest free one each when it took off, and the others none; returns (uav, level) per take-off."""
    got, tick = [], 0
    while tick * 0.01 < until_s and not m.all_done:
        tick += 2
        held = {int(m.level[u]) for u in range(m.n) if m.level[u] >= 0}
        for u, what, _ in m.update(tick, tick * 0.01):
            if what == "takeoff":  # (several may take off at one step: each takes the lowest left)
                assert m.level[u] == min(set(range(m.n)) - held)
                held.add(int(m.level[u]))
                got.append((u, int(m.level[u])))
        airborne = [u for u in range(m.n) if m.flying[u]]
        assert sorted(int(m.level[u]) for u in airborne) == sorted({int(m.level[u]) for u in airborne})
        assert all(m.level[u] == -1 for u in range(m.n) if not m.flying[u])
    return got


def test_cruise_levels_follow_the_uavs_in_the_air_not_their_index(plan, tmp_path) -> None:
    """Two UAVs in the air at once cruise at different levels; a UAV alone in the air, whatever its
    index, cruises at the lowest (a level per index put a large fleet's last UAV tens of metres up)."""
    together = mission(plan, tmp_path, lambda g: replace(g, edges=(), conflicts=()))
    together.dag.remove_edges_from(list(together.dag.edges))
    got = levels_flown(together, 500.0)
    assert together.all_done and sorted(k for _, k in got) == [0, 1]
    alone = mission(plan, tmp_path)
    slots = {s.uav for s in alone.graph.schedule.slots}
    got = levels_flown(alone, 500.0)
    assert alone.all_done and len(got) == 2
    first, second = got  # chunk 1 rests on chunk 0: its UAV takes off once chunk 0 is done
    assert first[1] == 0 and second[1] in (0, 1) and len(slots) == 2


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


def slab_stack(k: int, layer: float = 0.012) -> ChunkPlan:
    """A 10 x 8 cm slab of ``k`` stacked chunks, each ``layer`` thick resting on the one below."""
    chunks, planes = [], []
    for i in range(k):
        box = trimesh.creation.box((0.10, 0.08, layer))
        box.apply_translation((0.0, 0.0, (i + 0.5) * layer))
        base = Plane((0.0, 0.0, 1.0), (0.0, 0.0, i * layer)) if i else None
        bounds = tuple(b for b in ((base, 1) if base else None,
                                   (Plane((0.0, 0.0, 1.0), (0.0, 0.0, (i + 1) * layer)), -1) if i < k - 1 else None)
                       if b is not None)
        chunks.append(Chunk(i, box, float(box.volume), i, base_plane=base, bounds=bounds))
        if i:
            planes.append(base)
    tree = BSPNode(chunk_id=k - 1)
    for i in reversed(range(k - 1)):
        tree = BSPNode(plane=planes[i], negative=(BSPNode(chunk_id=i),), positive=(tree,))
    total = float(sum(c.mesh.volume for c in chunks))
    return ChunkPlan(tuple(chunks), tree, True, 0.0, 0.0, total, (5e-4, 5e-4), 0.6)


def test_pool_holds_only_the_tracks_in_flight(tmp_path) -> None:
    """Over a print of 2 or 6 chunks the pool holds, at every step, only each UAV's current track
    and the print track it flies to; so its peak is bounded by the fleet's size, not the print's
    length, and the pool's array does not grow with the number of chunks."""
    out = {}
    for k in (2, 6):
        m = mission(slab_stack(k), tmp_path / str(k))
        peak_bound, longest_leg = 0, 0
        tick = 0
        while not m.all_done and tick < 200_000:
            tick += 2
            m.update(tick, tick * 0.01)
            held = {int(a) for a in m.offset} | {int(a) for a in m._print if a >= 0}
            assert m.pool.used == sum(m.pool._held[a] for a in held)  # nothing else is held
            peak_bound = max(peak_bound, m.pool.used)
            longest_leg = max([longest_leg] + [m.pool._held[int(a)] for a in m._leg if a >= 0])
        assert m.all_done and all(log.state == ChunkState.DONE for log in m.log.values())
        rows = [s.rows for s in m.summary.values()]
        assert m.pool.peak == peak_bound
        # at most a print track and a leg per UAV: never every chunk's track
        assert m.pool.peak <= m.n * (max(rows) + longest_leg)
        out[k] = (m.pool.peak, len(m.pool.data), sum(rows))
    (p2, n2, all2), (p6, n6, all6) = out[2], out[6]
    assert all6 > 2.5 * all2  # a print three times as long
    assert n6 == n2  # the pool's array did not grow with it
    assert p6 <= 1.1 * p2  # its peak is the same up to the legs' lengths
    assert p6 < 0.6 * all6  # well below every track at once


def test_reset_holds_every_uav_at_its_dock_on_the_same_rows(plan, tmp_path) -> None:
    """The dock hold track is built once per point: every reset puts the same rows in the pool, the
    rows of a fresh ``leg_track`` from the dock to itself."""
    from aerial_print_env.sim.references import leg_track

    m = mission(plan, tmp_path)
    first = [m.pool.data[m.offset[u]:m.offset[u] + m.length[u]].copy() for u in range(m.n)]
    play(m, 3.0)
    m.reset()
    for u in range(m.n):
        assert m.length[u] == 1 and m.phase[u] in (Phase.DOCKED, Phase.FINISHED)
        rows = m.pool.data[m.offset[u]:m.offset[u] + 1]
        np.testing.assert_array_equal(rows, first[u])
        np.testing.assert_array_equal(rows, leg_track(m.docks[u], m.docks[u], m.cfg, m.dt).rows[:1])
