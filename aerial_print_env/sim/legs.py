"""Point-to-point flight legs for the fleet: rest-to-rest septic polynomials evaluated for all UAVs at once.

A leg takes the body from A to B in time T along a straight line with the profile
s(u) = 35u^4 - 84u^5 + 70u^6 - 20u^7 (u = (t - t0) / T): velocity, acceleration and jerk are zero
at both ends, so legs chain smoothly and the controller's feed-forward stays bounded.
"""

from __future__ import annotations

import numpy as np

#: largest ds/du and d2s/du2 of the septic profile (at u = 1/2 and u = 0.2764)
PEAK_VELOCITY = 2.1875
PEAK_ACCELERATION = 7.5132


def leg_duration(distance: np.ndarray | float, max_velocity: float, max_acceleration: float,
                 minimum: float = 0.5) -> np.ndarray:
    """Shortest T whose septic leg over ``distance`` keeps within the speed and acceleration limits, s."""
    d = np.asarray(distance, dtype=float)
    t = np.maximum(PEAK_VELOCITY * d / max_velocity, np.sqrt(PEAK_ACCELERATION * d / max_acceleration))
    return np.maximum(t, minimum)


def septic(u: np.ndarray) -> tuple[np.ndarray, ...]:
    """s and its first four derivatives with respect to u, for u clipped to [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    u2 = u * u
    u3 = u2 * u
    u4 = u3 * u
    s = u4 * (35.0 - 84.0 * u + 70.0 * u2 - 20.0 * u3)
    ds = u3 * (140.0 - 420.0 * u + 420.0 * u2 - 140.0 * u3)
    dds = u2 * (420.0 - 1680.0 * u + 2100.0 * u2 - 840.0 * u3)
    ddds = u * (840.0 - 5040.0 * u + 8400.0 * u2 - 4200.0 * u3)
    dddds = 840.0 - 10080.0 * u + 25200.0 * u2 - 16800.0 * u3
    return s, ds, dds, ddds, dddds


def evaluate_legs(a: np.ndarray, b: np.ndarray, t0: np.ndarray, duration: np.ndarray, t: float | np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration, jerk, snap (N, 3) of N legs at time(s) ``t``."""
    duration = np.asarray(duration, dtype=float)
    u = (np.asarray(t, dtype=float) - t0) / duration
    s, ds, dds, ddds, dddds = septic(u)
    inside = (u > 0) & (u < 1)
    d = b - a
    inv = 1.0 / duration
    pos = a + s[:, None] * d
    vel = np.where(inside[:, None], (ds * inv)[:, None] * d, 0.0)
    acc = np.where(inside[:, None], (dds * inv**2)[:, None] * d, 0.0)
    jerk = np.where(inside[:, None], (ddds * inv**3)[:, None] * d, 0.0)
    snap = np.where(inside[:, None], (dddds * inv**4)[:, None] * d, 0.0)
    return pos, vel, acc, jerk, snap
