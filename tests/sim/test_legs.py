"""Septic rest-to-rest legs: end conditions, limits, and exact derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from aerial_print_env.sim.legs import PEAK_ACCELERATION, PEAK_VELOCITY, evaluate_legs, leg_duration, septic


def test_profile_ends_at_rest() -> None:
    s0, s1 = septic(np.array([0.0])), septic(np.array([1.0]))
    assert s0[0][0] == 0.0 and s1[0][0] == pytest.approx(1.0)
    for k in (1, 2, 3):
        assert s0[k][0] == 0.0 and s1[k][0] == pytest.approx(0.0, abs=1e-9)


def test_peaks_match_constants() -> None:
    u = np.linspace(0, 1, 200001)
    _, ds, dds, _, _ = septic(u)
    assert ds.max() == pytest.approx(PEAK_VELOCITY, rel=1e-6)
    assert dds.max() == pytest.approx(PEAK_ACCELERATION, rel=1e-4)


def test_duration_respects_limits() -> None:
    for d in (0.05, 1.0, 7.0):
        t = float(leg_duration(d, 0.5, 1.0))
        times = np.linspace(0, t, 2001)
        a, b = np.zeros((len(times), 3)), np.tile([d, 0, 0], (len(times), 1))
        _, vel, acc, _, _ = evaluate_legs(a, b, np.zeros(len(times)), np.full(len(times), t), times)
        assert np.abs(vel).max() <= 0.5 + 1e-9 and np.abs(acc).max() <= 1.0 + 1e-6


def test_derivatives_are_consistent() -> None:
    t = np.linspace(0, 3, 3001)
    a = np.tile([0.0, 1.0, 2.0], (len(t), 1))
    b = np.tile([1.0, -1.0, 3.0], (len(t), 1))
    pos, vel, acc, jerk, snap = evaluate_legs(a, b, np.full(len(t), 0.5), np.full(len(t), 2.0), t)
    dt = t[1] - t[0]
    inside = (t > 0.52) & (t < 2.48)  # snap jumps at the ends (jerk is zero there), so test inside
    for f, df in ((pos, vel), (vel, acc), (acc, jerk), (jerk, snap)):
        np.testing.assert_allclose(np.gradient(f, dt, axis=0)[inside], df[inside], atol=2e-3 * max(1, np.abs(df).max()))
    np.testing.assert_allclose(pos[0], a[0])
    np.testing.assert_allclose(pos[-1], b[0])
