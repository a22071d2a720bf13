"""The controller's vehicle parameters from the fleet config: the composition, bit for bit as written out."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.config import load_config
from aerial_print_env.config.fleet import FleetConfig
from aerial_print_env.flight.kinematics import arm_vector
from aerial_print_env.flight.params import VehicleParams


def composed(fleet: FleetConfig, material: np.ndarray, n: int) -> VehicleParams:
    """The composition spelled out: body, tank cylinder (height 2.5 r) and the arm's point mass."""
    caps = np.array([fleet.capacities_m3[i % len(fleet.capacities_m3)] for i in range(n)])
    u, arm = fleet.uav, fleet.arm
    m_tank = u.tank_mass + fleet.extruder.density * material
    r = (caps / (2.5 * math.pi)) ** (1.0 / 3.0)
    h = 2.5 * r
    r_arm = arm_vector(arm.tilt, arm.length_to_joint, arm.length_to_nozzle)
    mass = u.mass + m_tank + arm.mass
    inertia = np.zeros((n, 3, 3))
    inertia[:] = np.diag(u.inertia)
    ixx = m_tank * (3 * r * r + h * h) / 12.0
    inertia[:, [0, 1, 2], [0, 1, 2]] += np.stack((ixx, ixx, 0.5 * m_tank * r * r), -1)
    inertia += arm.mass * (np.dot(r_arm, r_arm) * np.eye(3) - np.outer(r_arm, r_arm))
    com = (arm.mass * r_arm)[None, :] / mass[:, None]
    return VehicleParams(mass, inertia, com, u.rotor_arm * np.ones(n), u.torque_coefficient * np.ones(n),
                         u.max_rotor_thrust * np.ones(n))


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 5), st.floats(0.0, 1.0), st.floats(0.2, 3.0))
def test_from_fleet_is_the_composition(n: int, fill: float, arm_mass: float) -> None:
    """For any fleet size, fill and arm mass (a new config each time, so the cached parts of one fleet
    never serve another), bit for bit."""
    fleet = load_config().fleet
    fleet = replace(fleet, arm=replace(fleet.arm, mass=arm_mass))
    caps = np.array([fleet.capacities_m3[i % len(fleet.capacities_m3)] for i in range(n)])
    material = fill * caps * np.linspace(1.0, 0.5, n)
    for _ in range(2):  # the second call takes the cached parts
        got, want = VehicleParams.from_fleet(fleet, material, n), composed(fleet, material, n)
        for name in ("mass", "inertia", "com", "rotor_arm", "torque_coefficient", "max_thrust"):
            np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)
    full = VehicleParams.from_fleet(fleet, None, n)
    np.testing.assert_array_equal(full.mass, composed(fleet, caps, n).mass)
    assert not VehicleParams.from_fleet(fleet, material, n, com_compensation=False).com.any()
