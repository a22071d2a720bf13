"""X-quadrotor control allocation: collective thrust and body moments <-> four rotor thrusts.

Rotor layout (body frame, x forward, z up): rotor ``k`` at azimuth 45 deg + k * 90 deg, so
k=0 at (+a, +a), k=1 at (-a, +a), k=2 at (-a, -a), k=3 at (+a, -a) with a = rotor_arm / sqrt(2).
Diagonal rotors (0, 2) and (1, 3) spin the same way: rotors 0 and 2 turn
clockwise seen from above and push a counter-clockwise (+z) reaction torque ``kappa * T``;
rotors 1 and 3 the opposite. So with ``w = [f, Mx, My, Mz]`` and ``T`` the rotor thrusts,

    f  = T0 + T1 + T2 + T3
    Mx = a (T0 + T1 - T2 - T3)         (y_k * T_k summed)
    My = a (-T0 + T1 + T2 - T3)        (-x_k * T_k summed)
    Mz = kappa (T0 - T1 + T2 - T3)

``w = A T``; A has rank 4 whenever a > 0 and kappa > 0, and ``T = A^-1 w``.

Saturation keeps priorities: the collective thrust first (clipped to [0, 4 T_max]), then the
roll/pitch moment (scaled down by the largest factor in [0, 1] that keeps every rotor within
[0, T_max]), then the yaw moment (scaled likewise in what room is left). Each factor is found in
closed form per rotor, in the compiled law (:func:`aerial_print_env.flight.kernel.lee_fleet`);
``tests/flight/reference_allocation.py`` holds the plain numpy version the tests compare it with.
"""

from __future__ import annotations

import math

import numpy as np

#: rotor positions as multiples of a = rotor_arm / sqrt(2), and spin signs (+1: +z reaction torque)
ROTOR_XY = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
ROTOR_SPIN = np.array([1.0, -1.0, 1.0, -1.0])


def rotor_positions(rotor_arm: float) -> np.ndarray:
    """The (4, 3) rotor centres in the body frame, m (z = 0, the rotor plane)."""
    a = rotor_arm / math.sqrt(2.0)
    return np.column_stack([ROTOR_XY * a, np.zeros(4)])


def allocation_matrix(rotor_arm: float, torque_coefficient: float) -> np.ndarray:
    """The 4x4 matrix A with [f, Mx, My, Mz] = A @ rotor thrusts."""
    if rotor_arm <= 0 or torque_coefficient <= 0:
        raise ValueError(
            f"allocation needs rotor_arm > 0 and torque_coefficient > 0 (rank 4), got {rotor_arm!r}"
            f" and {torque_coefficient!r}"
        )
    p = rotor_positions(rotor_arm)
    return np.vstack([np.ones(4), p[:, 1], -p[:, 0], torque_coefficient * ROTOR_SPIN])


class Allocator:
    """The allocation of N identical-layout quadrotors: A, its inverse and the thrust limits, as the
    compiled law takes them (its packed parameters).

    ``rotor_arm``, ``torque_coefficient`` and ``max_thrust`` are scalars or (N,) arrays.
    """

    def __init__(self, rotor_arm: float | np.ndarray, torque_coefficient: float | np.ndarray,
                 max_thrust: float | np.ndarray, n: int = 1) -> None:
        arm = np.broadcast_to(np.asarray(rotor_arm, float), (n,))
        kap = np.broadcast_to(np.asarray(torque_coefficient, float), (n,))
        tmax = np.broadcast_to(np.asarray(max_thrust, float), (n,))
        if np.any(tmax <= 0) or not np.all(np.isfinite(tmax)):
            raise ValueError(f"max rotor thrust must be finite and > 0, got {tmax}")
        self.n = n
        self.A = np.stack([allocation_matrix(a, k) for a, k in zip(arm, kap)])  # (N, 4, 4)
        self.A_inv = np.linalg.inv(self.A)
        self.max_thrust = tmax.copy()
        self._tmax_col = self.max_thrust[:, None]
        # columns of A^-1: thrust pattern per unit of f, Mx, My, Mz
        self._t_f = self.A_inv[:, :, 0]
        self._t_rp = self.A_inv[:, :, 1:3]
        self._t_yaw = self.A_inv[:, :, 3]
