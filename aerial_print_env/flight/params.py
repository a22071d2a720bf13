"""Rigid-body parameters of each UAV as the controller sees it, from the fleet config.

One source of truth shared with the MJCF generator (:mod:`aerial_print_env.sim.mjcf`): the body
(mass and diagonal inertia at the body origin), the material tank centred on the body origin
(a solid cylinder whose mass is the empty tank plus the material left; its inertia scales with
its mass), and the arm, a point mass ``arm.mass`` at the nozzle end, held at the configured tilt.
Masses are composed about the body origin (parallel-axis theorem), so ``com`` is the composite
centre of mass in the body frame; it is not at the origin because the arm hangs below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..config.fleet import GRAVITY as GRAVITY  # re-exported: the MJCF and the controller read it here
from ..config.fleet import FleetConfig


def tank_dimensions(capacity_m3: float | np.ndarray) -> tuple:
    """Radius and height (m) of the cylindrical tank holding ``capacity_m3`` (height = 2.5 radius)."""
    r = (np.asarray(capacity_m3, float) / (2.5 * math.pi)) ** (1.0 / 3.0)
    return (float(r), 2.5 * float(r)) if r.ndim == 0 else (r, 2.5 * r)


def tank_inertia(mass: float | np.ndarray, capacity_m3: float | np.ndarray) -> np.ndarray:
    """Diagonal inertia (..., 3) of full-height tank cylinders of ``mass``, kg m^2 (vectorised)."""
    r, h = tank_dimensions(capacity_m3)
    m = np.asarray(mass, float)
    ixx = m * (3 * r * r + h * h) / 12.0
    return np.stack((ixx, ixx, 0.5 * m * r * r), -1)


#: the material-independent parts of :meth:`VehicleParams.from_fleet` per fleet config and size, which
#: the payload's mass model rebuilds every 0.5 s per UAV: id -> (config, n, parts); a few entries
_STATIC: dict[tuple[int, int], tuple[FleetConfig, tuple]] = {}


def _static_parts(fleet: FleetConfig, n: int) -> tuple:
    """Capacities (n,), the arm vector (3,), the body's inertia (n, 3, 3), the arm's inertia term
    (3, 3), the tanks' radii and heights (n,) of ``n`` UAVs of ``fleet`` (read-only; cached)."""
    hit = _STATIC.get((id(fleet), n))
    if hit is not None and hit[0] is fleet:
        return hit[1]
    from .kinematics import arm_vector

    all_caps = fleet.capacities_m3
    caps = np.array([all_caps[i % len(all_caps)] for i in range(n)])
    arm = fleet.arm
    r_arm = arm_vector(arm.tilt, arm.length_to_joint, arm.length_to_nozzle)
    base = np.zeros((n, 3, 3))
    base[:] = np.diag(fleet.uav.inertia)
    arm_inertia = arm.mass * (np.dot(r_arm, r_arm) * np.eye(3) - np.outer(r_arm, r_arm))
    radius, height = tank_dimensions(caps)
    parts = (caps, r_arm, base, arm_inertia, radius, height)
    for a in parts:
        a.flags.writeable = False
    if len(_STATIC) >= 16:
        _STATIC.clear()
    _STATIC[id(fleet), n] = (fleet, parts)
    return parts


@dataclass(frozen=True, eq=False)
class VehicleParams:
    """Per-UAV arrays: ``mass`` (N,), ``inertia`` (N, 3, 3) about the body origin, ``com`` (N, 3)
    in the body frame, ``rotor_arm``, ``torque_coefficient``, ``max_thrust`` (N,)."""

    mass: np.ndarray
    inertia: np.ndarray
    com: np.ndarray
    rotor_arm: np.ndarray
    torque_coefficient: np.ndarray
    max_thrust: np.ndarray

    @property
    def n(self) -> int:
        return len(self.mass)

    @property
    def thrust_to_weight(self) -> np.ndarray:
        """Four rotors' full thrust over the current weight, (N,)."""
        return 4.0 * self.max_thrust / (self.mass * GRAVITY)

    @classmethod
    def from_fleet(cls, fleet: FleetConfig, material_m3: np.ndarray | float | None = None,
                   n: int | None = None, com_compensation: bool = True) -> "VehicleParams":
        """Composite parameters of ``n`` UAVs (default ``fleet.count``) carrying ``material_m3``
        (default: full tanks). ``com_compensation=False`` reports the com at the origin."""
        n = fleet.count if n is None else n
        caps, r_arm, base, arm_inertia, radius, height = _static_parts(fleet, n)
        mat = caps.copy() if material_m3 is None else np.broadcast_to(np.asarray(material_m3, float), (n,))
        if np.any(mat < 0) or np.any(mat > caps * (1 + 1e-9)):
            raise ValueError(f"material_m3 must be within [0, capacity] per UAV, got {mat} for {caps}")
        u, arm = fleet.uav, fleet.arm  # the masses as FleetConfig.full_mass composes them
        m_tank = u.tank_mass + fleet.extruder.density * mat
        mass = u.mass + m_tank + arm.mass
        inertia = base.copy()
        ixx = m_tank * (3 * radius * radius + height * height) / 12.0  # tank_inertia's terms, in its order
        inertia[:, 0, 0] += ixx
        inertia[:, 1, 1] += ixx
        inertia[:, 2, 2] += 0.5 * m_tank * radius * radius
        inertia += arm_inertia
        com = (arm.mass * r_arm)[None, :] / mass[:, None]
        if not com_compensation:
            com = np.zeros_like(com)
        ones = np.ones(n)
        return cls(mass, inertia, com, u.rotor_arm * ones, u.torque_coefficient * ones,
                   u.max_rotor_thrust * ones)

    def with_mass(self, mass: np.ndarray, inertia: np.ndarray | None = None) -> "VehicleParams":
        """A copy with new mass (and inertia), e.g. as the tanks empty; the arm's share of the
        centre-of-mass offset scales with 1 / mass."""
        mass = np.asarray(mass, float)
        return replace(self, mass=mass, com=self.com * (self.mass / mass)[:, None],
                       inertia=self.inertia if inertia is None else np.asarray(inertia, float))
