"""baselines/noise_ceiling.py: the steady-state Kalman gain is the fixed point of the filter's recursion."""

from __future__ import annotations

import numpy as np

from .scripts import load_script


def _script():
    return load_script("noise_ceiling")


def test_kalman_gain_is_the_recursions_fixed_point() -> None:
    dt, sa, sp, sv = 0.01, 1.0, 0.002, 0.01
    F = np.array([[1.0, dt], [0.0, 1.0]])
    G = np.array([0.5 * dt * dt, dt])
    Q, R = sa**2 * np.outer(G, G), np.diag([sp**2, sv**2])
    P = np.eye(2)
    for _ in range(20000):  # predict, update: the prior covariance converges
        K = P @ np.linalg.inv(P + R)
        P = F @ ((np.eye(2) - K) @ P) @ F.T + Q
    np.testing.assert_allclose(_script().kalman_gain(dt, sa, sp, sv), P @ np.linalg.inv(P + R), rtol=1e-6, atol=1e-9)


def test_stronger_process_noise_trusts_the_measurement_more() -> None:
    k = _script().kalman_gain
    assert k(0.01, 3.0, 0.002, 0.01)[0, 0] > k(0.01, 0.3, 0.002, 0.01)[0, 0]
