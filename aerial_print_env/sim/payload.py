"""How the model's tanks and the controller's mass model follow the material left.

One rule for the fleet simulator (:class:`~aerial_print_env.sim.world.FleetSim`) and the one-UAV
runner (:func:`~aerial_print_env.sim.runner.simulate`): MuJoCo's tank bodies take the material at
every update (their mass acts on the dynamics at once); the controller's masses, inertias and
centres of mass follow at most every :data:`MASS_UPDATE_S` (a controller's model of its payload
lags what it carries, and rebuilding its packed parameters every tick would cost for nothing).
"""

from __future__ import annotations

import numpy as np

from ..config.fleet import FleetConfig
from ..flight.controller import SE3Controller
from ..flight.params import VehicleParams
from .mjcf import TankMass

MASS_UPDATE_S = 0.5  #: the controller's mass model follows the tanks at this period, s


class PayloadFollower:
    """Keeps ``tank`` (the model's tank bodies) and ``controller`` (its vehicle parameters) in step
    with the material in the tanks, starting at time ``t0``."""

    def __init__(self, tank: TankMass, fleet: FleetConfig, controller: SE3Controller, t0: float = 0.0) -> None:
        self.tank, self.fleet, self.controller = tank, fleet, controller
        self._next = t0 + MASS_UPDATE_S

    def update(self, material_m3: np.ndarray, time_s: float) -> None:
        """The tanks now hold ``material_m3`` (N,) at ``time_s``."""
        self.tank.set(material_m3)
        if time_s >= self._next - 1e-12:
            self.controller.set_params(VehicleParams.from_fleet(self.fleet, material_m3=material_m3,
                                                                n=self.controller.n))
            self._next = time_s + MASS_UPDATE_S
