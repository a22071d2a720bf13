"""The batched world's compiled helpers against the one-UAV code they stand for: every lane's beads
in one ``lay_lanes`` call equal each lane's own ``Deposition.deposit``, bit for bit."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.sim.batch import _DEP_STATE, lay_lanes
from aerial_print_env.sim.deposition import Deposition

SPACING, DT = 0.005, 0.01


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 6), k=st.integers(1, 12), calls=st.integers(1, 6))
def test_lay_lanes_is_each_lanes_deposit(seed: int, n: int, k: int, calls: int) -> None:
    """Lanes that extrude, travel (nothing flows: a stopped extruder's pending material is laid) and
    stop and start, over several calls: the same beads in the same order and the same lane state."""
    rng = np.random.default_rng(seed)
    lanes = [Deposition(1, SPACING) for _ in range(n)]
    state = {f: np.zeros((n, *sh), dt) for f, sh, dt in _DEP_STATE}
    for f, view in state.items():
        for i, d in enumerate(lanes):
            view[i] = getattr(d, f)[0]
    t0 = rng.uniform(0.0, 5.0, n)
    start = rng.normal(scale=0.05, size=(n, 3))
    for _ in range(calls):
        pos = start + np.cumsum(rng.normal(scale=0.003, size=(k + 1, n, 3)), axis=0)
        start = pos[-1]
        mode = rng.integers(0, 3, n)  # 0 travel, 1 extruding, 2 on and off
        on = np.where(mode[None, :] == 1, True, np.where(mode[None, :] == 0, False, rng.random((k, n)) < 0.6))
        vol = rng.uniform(1e-9, 1e-7, size=(k, n)) * on
        chunk = np.full((k, n), 3, dtype=np.int64)
        ref = np.cumsum(rng.uniform(0.0, 0.002, size=(k, n)), axis=0)
        expected = [d.deposit(np.ascontiguousarray(pos[:, i:i + 1]), np.ascontiguousarray(vol[:, i:i + 1]),
                              chunk[:, i:i + 1], float(t0[i]), DT, np.ascontiguousarray(ref[:, i:i + 1]))
                    for i, d in enumerate(lanes)]
        centre, volume, when, bead_chunk, bead_ref, lane, counts = lay_lanes(
            pos, vol, chunk, ref, t0, DT, SPACING, *(state[f] for f, _, _ in _DEP_STATE))
        assert counts[0] == 0
        ends = np.cumsum(counts)
        for i, d in enumerate(lanes):
            a, b = ends[i], ends[i + 1]
            new = expected[i]
            assert b - a == len(new)
            np.testing.assert_array_equal(centre[a:b], d.centre[new])
            np.testing.assert_array_equal(volume[a:b], d.volume[new])
            np.testing.assert_array_equal(when[a:b], d.time[new])
            np.testing.assert_array_equal(bead_chunk[a:b], d.chunk[new])
            np.testing.assert_array_equal(bead_ref[a:b], d.ref[new])
            np.testing.assert_array_equal(lane[a:b], np.full(b - a, i))
            for f, view in state.items():
                np.testing.assert_array_equal(view[i], getattr(d, f)[0], err_msg=f)
        t0 = t0 + k * DT


def test_lay_lanes_refuses_a_bad_volume() -> None:
    n, k = 2, 3
    vol = np.full((k, n), 1e-8)
    vol[1, 1] = -1e-9
    state = [np.zeros((n, *sh), dt) for _, sh, dt in _DEP_STATE]
    *_, counts = lay_lanes(np.zeros((k + 1, n, 3)), vol, np.zeros((k, n), np.int64), np.zeros((k, n)), np.zeros(n),
                           DT, SPACING, *state)
    assert counts[0] == -1
