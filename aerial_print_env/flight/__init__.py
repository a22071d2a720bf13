"""flight stage: toolpath -> timed nozzle reference -> body reference (arm inversion) -> SE(3)
control -> rotor thrusts, and a single-UAV MuJoCo runner that scores the nozzle's tracking.

Main entry points: :func:`nozzle_reference`, :func:`body_reference_from`, :class:`SE3Controller`,
:class:`Allocator`, :func:`fly_toolpath`. The fleet simulator uses the controller with
:class:`FleetState` / :class:`FlatReference` arrays and :mod:`aerial_print_env.sim.mjcf`.
"""

# the sim package first: it picks MuJoCo's offscreen GL backend before the runner imports MuJoCo
from .. import sim as _sim  # noqa: F401
from .allocation import Allocation, Allocator, allocation_matrix
from .controller import ControlInfo, ControlInputError, SE3Controller, flat_feedforward
from .kinematics import arm_vector, body_position, body_reference, flat_attitude, forward
from .params import GRAVITY, VehicleParams
from .runner import TrackResult, fly_toolpath, simulate
from .state import FlatReference, FleetState
from .trajectory import Reference, body_reference_from, nozzle_reference

__all__ = [
    "GRAVITY",
    "Allocation",
    "Allocator",
    "ControlInfo",
    "ControlInputError",
    "FlatReference",
    "FleetState",
    "Reference",
    "SE3Controller",
    "TrackResult",
    "VehicleParams",
    "allocation_matrix",
    "arm_vector",
    "body_position",
    "body_reference",
    "body_reference_from",
    "flat_attitude",
    "flat_feedforward",
    "fly_toolpath",
    "forward",
    "nozzle_reference",
    "simulate",
]
