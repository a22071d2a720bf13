"""Beads: spacing along the nozzle path, material conservation, call-splitting invariance, PLY."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.sim.deposition import Deposition, read_beads_ply


def line_ticks(length: float, k: int, n: int = 1) -> np.ndarray:
    x = np.linspace(0.0, length, k + 1)
    pos = np.zeros((k + 1, n, 3))
    pos[:, :, 0] = x[:, None]
    pos[:, :, 1] = np.arange(n)[None, :]
    return pos


def test_beads_lie_on_the_path_at_the_spacing() -> None:
    dep = Deposition(1, spacing=0.005)
    k = 200
    pos = line_ticks(0.1, k)
    vol = np.full((k, 1), 1e-7)
    dep.deposit(pos, vol, np.zeros((k, 1), dtype=int), 0.0, 0.01)
    dep.finish()
    x = dep.centre[:, 0]
    assert dep.count == 20  # the last spaced bead falls on the end, so nothing is left to flush
    np.testing.assert_allclose(np.diff(x[:20]), 0.005, atol=1e-12)
    np.testing.assert_allclose(dep.centre[:, 1:], 0.0)
    assert dep.total_volume == pytest.approx(k * 1e-7, rel=1e-12)
    np.testing.assert_allclose(dep.volume[:20], 1e-7 * 0.005 / (0.1 / k), rtol=1e-9)
    assert np.all(np.diff(dep.time) >= 0)


def test_lingering_nozzle_leaves_one_big_bead_when_it_stops() -> None:
    dep = Deposition(1, spacing=0.005)
    pos = np.zeros((11, 1, 3))
    vol = np.full((10, 1), 1e-7)
    assert len(dep.deposit(pos, vol, np.zeros((10, 1), dtype=int), 0.0, 0.01)) == 0
    new = dep.deposit(np.zeros((2, 1, 3)), np.zeros((1, 1)), np.zeros((1, 1), dtype=int), 0.1, 0.01)
    assert len(new) == 1 and dep.volume[0] == pytest.approx(1e-6)


def test_travel_lays_nothing() -> None:
    dep = Deposition(2, spacing=0.005)
    dep.deposit(line_ticks(1.0, 50, 2), np.zeros((50, 2)), np.zeros((50, 2), dtype=int), 0.0, 0.01)
    assert dep.count == 0 and dep.finish().size == 0


def test_beads_carry_chunk_and_uav() -> None:
    dep = Deposition(3, spacing=0.01)
    k = 100
    vol = np.zeros((k, 3))
    vol[:, 1] = 1e-8
    chunk = np.full((k, 3), 7)
    dep.deposit(line_ticks(0.5, k, 3), vol, chunk, 0.0, 0.01)
    assert dep.count > 0 and set(dep.uav) == {1} and set(dep.chunk) == {7}
    np.testing.assert_allclose(dep.centre[:, 1], 1.0)


def test_bad_shapes_and_volumes_are_refused() -> None:
    dep = Deposition(2, spacing=0.01)
    with pytest.raises(ValueError, match="deposit expects"):
        dep.deposit(np.zeros((3, 2, 3)), np.zeros((3, 2)), np.zeros((3, 2)), 0.0, 0.01)
    with pytest.raises(ValueError, match=">= 0"):
        dep.deposit(np.zeros((2, 2, 3)), -np.ones((1, 2)), np.zeros((1, 2)), 0.0, 0.01)
    with pytest.raises(ValueError, match="spacing"):
        Deposition(1, spacing=0.0)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    k=st.integers(1, 60),
    n=st.integers(1, 4),
    splits=st.lists(st.integers(1, 59), max_size=4),
    continuous=st.booleans(),
)
def test_material_is_conserved_and_splitting_calls_changes_nothing(seed: int, k: int, n: int,
                                                                   splits: list[int],
                                                                   continuous: bool) -> None:
    rng = np.random.default_rng(seed)
    pos = np.cumsum(rng.normal(scale=0.004, size=(k + 1, n, 3)), axis=0)
    on = np.ones((k, n), dtype=bool) if continuous else rng.random((k, n)) < 0.7
    vol = rng.uniform(1e-9, 1e-7, size=(k, n)) * on
    chunk = np.zeros((k, n), dtype=int)
    whole = Deposition(n, spacing=0.005, capacity=2)
    whole.deposit(pos, vol, chunk, 0.0, 0.01)
    whole.finish()
    assert whole.total_volume == pytest.approx(vol.sum(), rel=1e-9, abs=1e-18)
    cuts = sorted({c for c in splits if c < k})
    parts = Deposition(n, spacing=0.005)
    edges = [0, *cuts, k]
    for a, b in zip(edges[:-1], edges[1:]):
        parts.deposit(pos[a : b + 1], vol[a:b], chunk[a:b], a * 0.01, 0.01)
    parts.finish()
    assert parts.total_volume == pytest.approx(vol.sum(), rel=1e-9, abs=1e-18)
    arc = (np.linalg.norm(np.diff(pos, axis=0), axis=2) * on).sum(axis=0)
    np.testing.assert_allclose(whole.arc, arc)
    np.testing.assert_allclose(parts.arc, arc)
    # one bead per spacing of extruding arc, plus at most one flush per stop (and the final one)
    stops = (on[:-1] & ~on[1:]).sum() + n
    assert np.floor(arc / 0.005).sum() <= whole.count <= np.floor(arc / 0.005).sum() + stops
    if continuous:  # no stop inside: the beads do not depend on how the ticks were split
        a, b = np.lexsort((whole.time, whole.uav)), np.lexsort((parts.time, parts.uav))
        np.testing.assert_allclose(parts.centre[b], whole.centre[a], atol=1e-12)
        np.testing.assert_allclose(parts.volume[b], whole.volume[a], rtol=1e-9, atol=1e-20)
        np.testing.assert_allclose(parts.time[b], whole.time[a], atol=1e-12)


def test_ply_round_trip_and_trimesh_reads_it(tmp_path) -> None:
    dep = Deposition(2, spacing=0.005)
    k = 100
    vol = np.full((k, 2), 1e-8)
    dep.deposit(line_ticks(0.2, k, 2), vol, np.array([[1, 4]] * k), 0.0, 0.01)
    dep.finish()
    path = dep.save_ply(tmp_path / "beads.ply")
    back = read_beads_ply(path)
    np.testing.assert_allclose(back["centre"], dep.centre, atol=1e-6)
    np.testing.assert_array_equal(back["chunk"], dep.chunk)
    np.testing.assert_array_equal(back["uav"], dep.uav)
    np.testing.assert_allclose(back["volume"], dep.volume)
    cloud = trimesh.load(path)
    assert len(cloud.vertices) == dep.count
    assert len(np.unique(back["color"], axis=0)) == 2
