"""Arm kinematics: forward and inverse maps agree, and the trajectory-level inversion holds."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from aerial_print_env.config import ArmConfig, FleetConfig, FlightConfig
from aerial_print_env.flight import kinematics as K
from aerial_print_env.flight.shapes import square
from aerial_print_env.flight.trajectory import body_reference_from, nozzle_reference

L_EX, L_G = 0.25, 0.20


def test_arm_hangs_straight_down_at_zero_tilt():
    np.testing.assert_allclose(K.arm_vector(0.0, L_EX, L_G), [0.0, 0.0, -(L_EX + L_G)])
    p, axis = K.forward(np.zeros(3), np.eye(3), 0.0, L_EX, L_G)
    np.testing.assert_allclose(p, [0, 0, -0.45])
    np.testing.assert_allclose(axis, [0, 0, 1])


def test_positive_tilt_swings_the_nozzle_towards_minus_x():
    r = K.arm_vector(0.5, L_EX, L_G)
    assert r[0] == pytest.approx(-L_G * np.sin(0.5)) and r[2] == pytest.approx(-L_EX - L_G * np.cos(0.5))


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=3, max_size=3), st.floats(-1.5, 1.5),
       st.integers(0, 2 ** 31 - 1))
def test_forward_of_inverse_is_identity(p, theta, seed):
    rot = Rotation.random(random_state=seed).as_matrix()
    body = K.body_position(np.array(p), rot, theta, L_EX, L_G)
    nozzle, axis = K.forward(body, rot, theta, L_EX, L_G)
    np.testing.assert_allclose(nozzle, p, atol=1e-12)
    assert np.linalg.norm(axis) == pytest.approx(1.0)
    np.testing.assert_allclose(K.body_position(nozzle, rot, theta, L_EX, L_G), body, atol=1e-12)


def test_flat_attitude_tilts_towards_the_acceleration():
    rot = K.flat_attitude(np.array([[1.0, 0.0, 0.0]]), np.zeros(1))[0]
    assert rot[0, 2] == pytest.approx(1.0 / np.hypot(1.0, 9.81))
    np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-12)


@pytest.mark.parametrize("tilt", [0.0, 0.4])
def test_body_reference_puts_the_nozzle_on_its_reference(tilt):
    fleet = FleetConfig(count=1, arm=ArmConfig(tilt=tilt))
    flight = FlightConfig()
    ref = nozzle_reference(square(0.2, 0.05, (0.5, 0.0)), fleet, flight)
    p_b, acc, rot = K.body_reference(ref.position, ref.yaw, ref.dt, tilt, L_EX, L_G, iterations=6)
    nozzle, _ = K.forward(p_b, rot, tilt, L_EX, L_G)
    assert np.abs(nozzle - ref.position).max() < 1e-5
    np.testing.assert_allclose(acc[1:-1, :2], K._second_difference(p_b, ref.dt)[1:-1, :2], atol=1e-6)
    body = body_reference_from(ref, fleet, flight)
    assert np.all(np.isfinite(body.omega_d)) and np.all(np.isfinite(body.domega_d))


def test_the_stable_inversion_leans_before_the_nozzle_moves():
    """Non-causal: the body starts moving (away from the turn) before a nozzle step-like move."""
    dt = 0.002
    t = np.arange(0, 6, dt)
    x = np.clip((t - 3.0) / 0.5, 0, 1) ** 3 * 0.05
    p_n = np.column_stack([x, 0 * t, 0 * t + 1.0])
    p_b, acc, _ = K.body_reference(p_n, 0 * t, dt, 0.0, L_EX, L_G)
    before = t < 2.99
    assert np.abs(p_b[before, 0]).max() > 1e-4  # moved before the nozzle
    assert abs(p_b[0, 0]) < 1e-6 and abs(p_b[-1, 0] - 0.05) < 1e-6  # at rest at the ends


def test_bad_inversion_name_and_arm_above_body_are_refused():
    z = np.zeros((10, 3))
    with pytest.raises(ValueError, match="inversion"):
        K.body_reference(z, np.zeros(10), 0.01, 0.0, L_EX, L_G, inversion="magic")
    with pytest.raises(ValueError, match="below the body"):
        K.body_reference(z, np.zeros(10), 0.01, 0.0, 0.0, 0.0)
