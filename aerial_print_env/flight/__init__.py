"""flight stage: toolpath -> timed nozzle reference -> body reference (arm inversion) -> SE(3)
control -> rotor thrusts.

Main entry points: :func:`nozzle_reference`, :func:`body_reference_from`, :class:`SE3Controller`,
:class:`Allocator`. The simulators (:mod:`aerial_print_env.sim`: the fleet, and
:func:`aerial_print_env.sim.runner.fly_toolpath` for one UAV) use the controller with
:class:`FleetState` / :class:`FlatReference` arrays.
"""

from .allocation import Allocator, allocation_matrix
from .controller import ControlInfo, ControlInputError, SE3Controller, flat_feedforward
from .kinematics import arm_vector, body_position, body_reference, flat_attitude, forward
from .params import GRAVITY, VehicleParams
from .state import FlatReference, FleetState
from .trajectory import Reference, body_reference_from, nozzle_reference

__all__ = [
    "GRAVITY",
    "Allocator",
    "ControlInfo",
    "ControlInputError",
    "FlatReference",
    "FleetState",
    "Reference",
    "SE3Controller",
    "VehicleParams",
    "allocation_matrix",
    "arm_vector",
    "body_position",
    "body_reference",
    "body_reference_from",
    "flat_attitude",
    "flat_feedforward",
    "forward",
    "nozzle_reference",
]
