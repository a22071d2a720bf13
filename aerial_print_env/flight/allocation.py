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
closed form per rotor, vectorised over the fleet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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


@dataclass(frozen=True, eq=False)
class Allocation:
    """Result of :meth:`Allocator.allocate`: rotor thrusts (N, 4) and what saturation did."""

    thrusts: np.ndarray
    wrench: np.ndarray  # (N, 4) the wrench [f, Mx, My, Mz] actually produced
    rp_scale: np.ndarray  # (N,) factor applied to the roll/pitch moment (1: untouched)
    yaw_scale: np.ndarray  # (N,) factor applied to the yaw moment
    saturated: np.ndarray  # (N,) bool: anything was clipped or scaled


class Allocator:
    """Maps wrenches to rotor thrusts within [0, max_thrust] for N identical-layout quadrotors.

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

    def wrench(self, thrusts: np.ndarray) -> np.ndarray:
        """[f, Mx, My, Mz] (N, 4) produced by rotor thrusts (N, 4)."""
        return np.einsum("nij,nj->ni", self.A, thrusts)

    @staticmethod
    def _max_scale(base: np.ndarray, delta: np.ndarray, tmax: np.ndarray) -> np.ndarray:
        """Largest s in [0, 1] with base + s * delta inside [0, tmax] for every rotor (base inside)."""
        pos, neg = delta > 1e-12, delta < -1e-12
        safe = np.where(pos | neg, delta, 1.0)
        lim = np.where(pos, (tmax[:, None] - base) / safe, np.where(neg, base / -safe, np.inf))
        return np.clip(lim.min(axis=1), 0.0, 1.0)

    def unsaturated(self, f: np.ndarray, moments: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        """Wrench (N, 4), rotor thrusts A^-1 w (N, 4) and whether all are within [0, T_max]
        (False also when any value is NaN: the comparisons fail)."""
        wrench = np.empty((self.n, 4))
        wrench[:, 0] = f
        wrench[:, 1:] = moments
        t_raw = (self.A_inv @ wrench[:, :, None])[:, :, 0]
        return wrench, t_raw, bool(t_raw.min() >= 0.0 and (t_raw - self._tmax_col).max() <= 0.0)

    def allocate(self, f: np.ndarray, moments: np.ndarray,
                 raw: tuple[np.ndarray, np.ndarray, bool] | None = None) -> Allocation:
        """Rotor thrusts for collective thrust ``f`` (N,) and body moments (N, 3), saturated
        (``raw``: the result of :meth:`unsaturated` when already computed)."""
        tmax = self.max_thrust
        wrench, t_raw, ok = self.unsaturated(f, moments) if raw is None else raw
        if ok:
            ones = np.ones(self.n)
            return Allocation(t_raw, wrench, ones, ones, np.zeros(self.n, bool))
        inside = np.all((t_raw >= 0.0) & (t_raw <= tmax[:, None]), axis=1)
        f_c = np.clip(f, 0.0, 4.0 * tmax)
        base = self._t_f * f_c[:, None]
        d_rp = np.einsum("nkj,nj->nk", self._t_rp, moments[:, :2])
        d_yaw = self._t_yaw * moments[:, 2:3]
        s_rp = np.where(inside, 1.0, self._max_scale(base, d_rp, tmax))
        base2 = base + s_rp[:, None] * d_rp
        s_yaw = np.where(inside, 1.0, self._max_scale(base2, d_yaw, tmax))
        t = np.where(inside[:, None], t_raw, np.clip(base2 + s_yaw[:, None] * d_yaw, 0.0, tmax[:, None]))
        return Allocation(t, self.wrench(t), s_rp, s_yaw, ~inside)
