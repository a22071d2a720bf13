"""Tracks on the controller grid: a chunk's print (exact material, rest at both ends) and legs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.sim.references import (BODY, BODY_VEL, EXTRUDING, FLOW, NOZZLE, WIDTH, Track, TrackPool,
                                             flat_from_rows, leg_track, print_track)
from aerial_print_env.slicing import slice_chunk

from .conftest import small_config


@pytest.fixture(scope="module")
def track_and_path(plan):
    cfg = small_config()
    tp = slice_chunk(plan.chunks[0], cfg.slicer)
    return print_track(tp, cfg, 0.01), tp, cfg


def test_print_track_lays_exactly_the_gcode_material(track_and_path) -> None:
    track, tp, _ = track_and_path
    rows = track.rows.astype(float)
    assert rows[:, FLOW].sum() * 0.01 == pytest.approx(tp.total_volume, rel=1e-6)
    assert np.all(rows[rows[:, EXTRUDING] < 0.5, FLOW] == 0)


def test_print_track_starts_and_ends_at_rest_above_the_start(track_and_path) -> None:
    track, tp, cfg = track_and_path
    rows = track.rows.astype(float)
    np.testing.assert_allclose(rows[[0, -1]][:, BODY_VEL], 0.0, atol=1e-6)
    top = max(tp.start[:, 2].max(), tp.end[:, 2].max()) + cfg.flight.approach_height
    np.testing.assert_allclose(rows[0, NOZZLE], [*tp.start[0, :2], top], atol=1e-5)
    hang = cfg.fleet.arm.length_to_joint + cfg.fleet.arm.length_to_nozzle
    assert rows[0, 2] - rows[0, NOZZLE][2] == pytest.approx(hang, abs=1e-4)


def test_leg_track_hangs_the_nozzle_below(track_and_path) -> None:
    _, _, cfg = track_and_path
    leg = leg_track([0, 0, 1.0], [1.0, 0.5, 2.0], cfg, 0.01, hold=0.5)
    rows = leg.rows.astype(float)
    np.testing.assert_allclose(rows[0, BODY], [0, 0, 1.0], atol=1e-6)
    np.testing.assert_allclose(rows[-1, BODY], [1.0, 0.5, 2.0], atol=1e-6)
    hang = cfg.fleet.arm.length_to_joint + cfg.fleet.arm.length_to_nozzle
    np.testing.assert_allclose(rows[:, BODY][:, 2] - rows[:, NOZZLE][:, 2], hang, atol=1e-5)
    assert np.linalg.norm(rows[:, BODY_VEL], axis=1).max() <= cfg.flight.max_velocity + 1e-6


def test_pool_gathers_and_adds_residuals(track_and_path) -> None:
    track, _, cfg = track_and_path
    pool = TrackPool([track])
    at = pool.add(leg_track([0, 0, 1.0], [0, 0, 1.5], cfg, 0.01))
    rows = pool.gather(np.array([0, at]))
    assert rows.dtype == np.float64
    ref = flat_from_rows(rows, np.ones((2, 3)), np.full((2, 3), 0.01))
    np.testing.assert_allclose(ref.acceleration, rows[:, 6:9] + 1.0)
    np.testing.assert_allclose(ref.position, rows[:, 0:3] + 0.01)
    pool.reset()
    assert pool.used == len(track)  # the fixed track stays, the leg is released


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.booleans(), st.integers(1, 40_000)), min_size=1, max_size=40))
def test_pool_recycles_released_rows(ops) -> None:
    """Adding and releasing tracks in any order: held tracks never overlap and keep their rows, the
    free list covers the rest, coalesced."""
    pool = TrackPool()
    held: dict[int, np.ndarray] = {}
    for k, (release, n) in enumerate(ops):
        if release and held:
            at = sorted(held)[n % len(held)]
            pool.release(at)
            del held[at]
        else:
            rows = np.full((n, WIDTH), k, dtype=np.float32)
            held[pool.add(Track(rows))] = rows
        spans = sorted((a, a + len(r)) for a, r in held.items())
        assert all(b0 <= a1 for (_, b0), (a1, _) in zip(spans, spans[1:]))
        assert pool.used == sum(len(r) for r in held.values())
        for a, r in held.items():
            assert np.array_equal(pool.data[a: a + len(r)], r)
        free = sum(n for _, n in pool._free)
        assert free + pool.used == len(pool.data)
        ends = [a + n for a, n in pool._free]
        assert all(e < a for e, (a, _) in zip(ends, pool._free[1:]))  # sorted, disjoint, never adjacent
    for a in list(held):
        pool.release(a)
    assert pool._free == [[0, len(pool.data)]]
