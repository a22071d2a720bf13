"""The one rule by which tanks and the controller's mass model follow the material."""

import mujoco
import numpy as np

from aerial_print_env.config import FleetConfig
from aerial_print_env.config.flight import FlightConfig
from aerial_print_env.flight.controller import SE3Controller
from aerial_print_env.flight.params import VehicleParams
from aerial_print_env.sim.mjcf import FleetIndex, TankMass, fleet_mjcf
from aerial_print_env.sim.payload import MASS_UPDATE_S, PayloadFollower


def test_tank_at_once_controller_at_its_period() -> None:
    fleet = FleetConfig()
    model = mujoco.MjModel.from_xml_string(fleet_mjcf(fleet, n_uavs=1, pads=[(0.0, 0.0, 0.0)]))
    idx = FleetIndex.from_model(model, 1)
    tank = TankMass(model, idx, fleet)
    full = tank.capacity.copy()
    ctrl = SE3Controller(VehicleParams.from_fleet(fleet, material_m3=full, n=1), FlightConfig())
    follow = PayloadFollower(tank, fleet, ctrl)
    m0 = float(ctrl.params.mass[0])
    follow.update(0.5 * full, 0.1)
    assert model.body_mass[idx.tank_body[0]] == tank.mass(0.5 * full)[0]  # the model at once
    assert ctrl.params.mass[0] == m0  # the controller not yet
    follow.update(0.5 * full, MASS_UPDATE_S)
    want = VehicleParams.from_fleet(fleet, material_m3=0.5 * full, n=1)
    np.testing.assert_allclose(ctrl.params.mass, want.mass)
    np.testing.assert_allclose(ctrl.params.inertia, want.inertia)
    assert ctrl.params.mass[0] < m0
