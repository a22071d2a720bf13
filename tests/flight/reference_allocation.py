"""The control allocation with its saturation priorities in plain numpy, as the compiled law must do it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aerial_print_env.flight.allocation import Allocator


@dataclass(frozen=True, eq=False)
class Allocation:
    """Result of :meth:`Allocator.allocate`: rotor thrusts (N, 4) and what saturation did."""

    thrusts: np.ndarray
    wrench: np.ndarray  # (N, 4) the wrench [f, Mx, My, Mz] actually produced
    rp_scale: np.ndarray  # (N,) factor applied to the roll/pitch moment (1: untouched)
    yaw_scale: np.ndarray  # (N,) factor applied to the yaw moment
    saturated: np.ndarray  # (N,) bool: anything was clipped or scaled


class ReferenceAllocator(Allocator):
    """Maps wrenches to rotor thrusts within [0, max_thrust] (the priorities of the module docstring)."""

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
