"""X-quad allocation: rank, spin pattern, round trip, and saturation priorities."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.flight.allocation import ROTOR_SPIN, allocation_matrix

from .reference_allocation import ReferenceAllocator

ARM, KAPPA, TMAX = 0.3, 0.016, 35.0


def test_allocation_matrix_has_rank_4():
    a = allocation_matrix(ARM, KAPPA)
    assert np.linalg.matrix_rank(a) == 4


def test_diagonal_rotors_spin_the_same_way_and_yaw_is_kappa_times_thrust():
    assert ROTOR_SPIN[0] == ROTOR_SPIN[2] and ROTOR_SPIN[1] == ROTOR_SPIN[3] and ROTOR_SPIN[0] != ROTOR_SPIN[1]
    a = allocation_matrix(ARM, KAPPA)
    for k in range(4):
        t = np.zeros(4)
        t[k] = 2.0
        w = a @ t
        assert w[0] == pytest.approx(2.0)
        assert w[3] == pytest.approx(ROTOR_SPIN[k] * KAPPA * 2.0)


def test_zero_arm_or_kappa_is_refused():
    with pytest.raises(ValueError, match="rank 4"):
        allocation_matrix(ARM, 0.0)


def test_round_trip_inside_the_limits():
    alloc = ReferenceAllocator(ARM, KAPPA, TMAX, n=2)
    f = np.array([70.0, 50.0])
    m = np.array([[0.5, -0.3, 0.05], [0.0, 0.2, -0.1]])
    out = alloc.allocate(f, m)
    assert not out.saturated.any()
    np.testing.assert_allclose(alloc.wrench(out.thrusts), np.column_stack([f, m]), atol=1e-12)


def test_saturation_keeps_thrust_before_roll_pitch_before_yaw():
    alloc = ReferenceAllocator(ARM, KAPPA, TMAX)
    out = alloc.allocate(np.array([70.0]), np.array([[20.0, 0.0, 0.0]]))  # roll beyond reach
    assert out.saturated[0]
    assert out.thrusts.sum() == pytest.approx(70.0)
    assert 0 < out.rp_scale[0] < 1
    out = alloc.allocate(np.array([70.0]), np.array([[1.0, 0.0, 5.0]]))  # yaw beyond reach
    assert out.rp_scale[0] == 1.0 and 0 <= out.yaw_scale[0] < 1
    assert out.wrench[0, 1] == pytest.approx(1.0)
    assert out.thrusts.sum() == pytest.approx(70.0)


def test_thrust_command_outside_the_range_is_clipped_and_reported():
    alloc = ReferenceAllocator(ARM, KAPPA, TMAX, n=2)
    out = alloc.allocate(np.array([500.0, -10.0]), np.zeros((2, 3)))
    assert out.saturated.all()
    np.testing.assert_allclose(out.thrusts[0], TMAX)
    np.testing.assert_allclose(out.thrusts[1], 0.0)


@settings(max_examples=200, deadline=None)
@given(st.floats(-50, 300), st.lists(st.floats(-40, 40), min_size=3, max_size=3))
def test_any_wrench_gives_thrusts_in_range(f, m):
    alloc = ReferenceAllocator(ARM, KAPPA, TMAX)
    out = alloc.allocate(np.array([f]), np.array([m]))
    assert np.all(out.thrusts >= -1e-9) and np.all(out.thrusts <= TMAX + 1e-9)
    assert out.thrusts.sum() == pytest.approx(min(max(f, 0.0), 4 * TMAX), abs=1e-6)
