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


class _NumpyDeposition(Deposition):
    """Deposition with the numpy ``deposit`` that :func:`aerial_print_env.sim.deposition.lay_beads` replaced."""

    def deposit(self, positions: np.ndarray, extruded: np.ndarray, chunk: np.ndarray, t0: float,
                dt: float) -> np.ndarray:
        """The vectorised numpy formulation the compiled kernel replaced, kept as the reference."""
        positions, extruded, chunk = self._checked(positions, extruded, chunk)
        k, n = extruded.shape
        if not extruded.any():
            return self._flush_stopped()
        if np.any(extruded < 0) or not np.all(np.isfinite(extruded)):
            raise ValueError("extruded volumes must be finite and >= 0")
        start = self.count
        on = extruded > 0
        step = positions[1:] - positions[:-1]
        seg = np.linalg.norm(step, axis=2) * on  # (K, N) extruding arc per tick
        cum_arc = self.arc[None, :] + np.cumsum(seg, axis=0)
        cum_vol = np.cumsum(extruded, axis=0)  # material since the call began
        s = self.spacing
        first = np.floor(self.arc / s).astype(np.int64) + 1
        last = np.floor(cum_arc[-1] / s).astype(np.int64)
        counts = np.maximum(last - first + 1, 0)
        total = int(counts.sum())
        if total:
            uav = np.repeat(np.arange(n), counts)
            offsets = np.cumsum(counts) - counts
            j = np.arange(total) - np.repeat(offsets, counts) + np.repeat(first, counts)
            arc = j * s
            # locate each bead's tick: first tick whose cumulative arc reaches the bead's arc
            span = float(cum_arc[-1].max()) + s + 1.0
            keyed = (cum_arc.T + span * np.arange(n)[:, None]).ravel()
            idx = np.searchsorted(keyed, arc + span * uav, side="left")
            tick = idx - uav * k
            tick = np.clip(tick, 0, k - 1)
            seg_b = seg[tick, uav]
            before = cum_arc[tick, uav] - seg_b
            frac = np.clip((arc - before) / np.where(seg_b > 0, seg_b, 1.0), 0.0, 1.0)
            centre = positions[tick, uav] + frac[:, None] * step[tick, uav]
            vol_before = np.where(tick > 0, cum_vol[np.maximum(tick - 1, 0), uav], 0.0)
            vol_abs = self.pending[uav] + vol_before + frac * extruded[tick, uav]
            prev = np.empty(total)
            prev[1:] = vol_abs[:-1]
            group_start = np.zeros(total, dtype=bool)
            group_start[offsets[counts > 0]] = True
            prev[group_start] = 0.0
            vol = vol_abs - prev
            group_end = np.r_[group_start[1:], True]
            laid = np.zeros(n)
            laid[uav[group_end]] = vol_abs[group_end]
            self.pending = self.pending + cum_vol[-1] - laid
            self._append(centre, vol, t0 + (tick + frac) * dt, chunk[tick, uav], uav)
        else:
            self.pending = self.pending + cum_vol[-1]
        self.arc = cum_arc[-1]
        # remember where each UAV last extruded, and flush the ones whose extruder stopped
        any_on = on.any(axis=0)
        last_on = k - 1 - np.argmax(on[::-1], axis=0)
        cols = np.arange(n)
        self.last_pos = np.where(any_on[:, None], positions[last_on + 1, cols], self.last_pos)
        self.last_time = np.where(any_on, t0 + (last_on + 1) * dt, self.last_time)
        self.last_chunk = np.where(any_on, chunk[last_on, cols], self.last_chunk)
        stopped = ~on[-1] & (self.pending > 0)
        if stopped.any():
            self._flush(np.flatnonzero(stopped))
        self.extruding = on[-1]
        self._update_idle()
        return np.arange(start, self.count)



@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2 ** 32 - 1))
def test_compiled_beads_equal_the_numpy_reference(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, spacing = int(rng.integers(1, 5)), float(rng.uniform(0.002, 0.02))
    fast, ref = Deposition(n, spacing), _NumpyDeposition(n, spacing)
    pos, t0 = rng.normal(0.0, 0.01, (1, n, 3)), 0.0
    for _ in range(int(rng.integers(1, 6))):
        k = int(rng.integers(1, 4))
        p = np.concatenate([pos[-1:], pos[-1:] + np.cumsum(rng.normal(0.0, 0.01, (k, n, 3)), 0)])
        ext = np.where(rng.random((k, n)) < 0.7, rng.uniform(0.0, 1e-7, (k, n)), 0.0)
        chunk = rng.integers(0, 3, (k, n))
        np.testing.assert_array_equal(fast.deposit(p, ext, chunk, t0, 0.01), ref.deposit(p, ext, chunk, t0, 0.01))
        for name in ("centre", "volume", "time", "chunk", "uav", "arc", "pending", "last_pos", "last_time",
                     "last_chunk", "extruding"):
            np.testing.assert_array_equal(getattr(fast, name), getattr(ref, name), err_msg=name)
        pos, t0 = p, t0 + k * 0.01


def test_beads_carry_the_reference_path_position_they_were_laid_at() -> None:
    """The reference runs 1 cm ahead of the nozzle along the same line: every bead knows it."""
    dep = Deposition(1, spacing=0.005)
    k = 200
    pos = line_ticks(0.1, k)
    ref = (np.linspace(0.0, 0.1, k + 1)[:-1] + 0.01)[:, None]  # at the start of each tick
    dep.deposit(pos[:101], np.full((100, 1), 1e-8), np.zeros((100, 1), int), 0.0, 0.01, ref=ref[:100])
    dep.deposit(pos[100:], np.full((100, 1), 1e-8), np.zeros((100, 1), int), 1.0, 0.01, ref=ref[100:])
    dep.finish()
    np.testing.assert_allclose(dep.ref, dep.centre[:, 0] + 0.01, atol=1e-9)
    with pytest.raises(ValueError, match="ref of shape"):
        dep.deposit(pos[:3], np.zeros((2, 1)) + 1e-9, np.zeros((2, 1), int), 2.0, 0.01, ref=np.zeros((3, 1)))


def test_finishing_one_uav_flushes_only_its_material() -> None:
    dep = Deposition(3, spacing=0.5)  # long spacing: everything stays pending
    k = 10
    dep.deposit(line_ticks(0.1, k, 3), np.full((k, 3), 1e-8), np.zeros((k, 3), int), 0.0, 0.01)
    new = dep.finish([1])
    assert len(new) == 1 and dep.uav[new[0]] == 1
    assert dep.pending[1] == 0.0 and dep.pending[0] > 0 and dep.pending[2] > 0
    assert len(dep.finish()) == 2


def test_ply_keeps_reference_drop_and_support(tmp_path) -> None:
    dep = Deposition(1, spacing=0.005)
    k = 40
    dep.deposit(line_ticks(0.1, k), np.full((k, 1), 1e-8), np.zeros((k, 1), int), 0.0, 0.01,
                ref=np.linspace(0, 0.1, k)[:, None])
    dep.finish()
    flags = np.arange(dep.count) % 2 == 0
    dep.set_support(np.arange(dep.count), np.where(flags, 0.02, 0.0), flags)
    back = read_beads_ply(dep.save_ply(tmp_path / "beads.ply"))
    np.testing.assert_allclose(back["ref"], dep.ref)
    np.testing.assert_allclose(back["drop"], dep.drop)
    np.testing.assert_array_equal(back["unsupported"], flags)


def test_a_truncated_or_foreign_bead_file_is_named(tmp_path) -> None:
    from aerial_print_env.sim.deposition import BeadFileError

    dep = Deposition(1, spacing=0.005)
    dep.deposit(line_ticks(0.1, 40), np.full((40, 1), 1e-8), np.zeros((40, 1), int), 0.0, 0.01)
    path = dep.save_ply(tmp_path / "beads.ply")
    data = path.read_bytes()
    path.write_bytes(data[:-10])
    with pytest.raises(BeadFileError, match="truncated"):
        read_beads_ply(path)
    path.write_bytes(b"hello")
    with pytest.raises(BeadFileError, match="not a PLY"):
        read_beads_ply(path)


def test_the_flow_check_names_nothing_valid_and_invalid() -> None:
    """``extrusion_state``: 0 when nothing flows, 1 for a valid flow, -1 for a negative or non-finite value."""
    from aerial_print_env.sim.deposition import extrusion_state, is_idle

    assert extrusion_state(np.zeros((2, 3))) == 0
    assert extrusion_state(np.array([[0.0, -0.0]])) == 0
    assert extrusion_state(np.array([[0.0, 1e-9]])) == 1
    for bad in (-1e-12, np.nan, np.inf):
        assert extrusion_state(np.array([[1e-9, bad]])) == -1
    dep = Deposition(2, spacing=0.01)
    with pytest.raises(ValueError, match="finite and >= 0"):
        dep.deposit(line_ticks(0.01, 1, 2), np.array([[np.nan, 0.0]]), np.zeros((1, 2), int), 0.0, 0.01)
    assert is_idle(np.zeros(2, bool), np.zeros(2)) and not is_idle(np.array([False, True]), np.zeros(2))
    assert not is_idle(np.zeros(2, bool), np.array([0.0, 1e-12]))
