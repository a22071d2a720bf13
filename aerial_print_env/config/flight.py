"""Settings of the flight stack: trajectory limits, SE(3) gains, rates."""

from __future__ import annotations

from dataclasses import dataclass

from .schema import bounded


@dataclass(frozen=True)
class FlightConfig:
    """Reference generation and tracking control.

    Gains are per unit of mass (kx, kv, ki) and per unit of inertia (kR, kOmega: the moment is
    -kR J e_R - kOmega J e_Omega), so one set of gains suits a full or an empty tank.
    """

    max_velocity: float = bounded(0.5, lo=0.0, lo_open=True, doc="m/s")
    max_acceleration: float = bounded(1.0, lo=0.0, lo_open=True, doc="m/s^2")
    print_acceleration: float = bounded(0.25, lo=0.0, lo_open=True,
                                        doc="acceleration limit while extruding (small: the arm magnifies tilt), m/s^2")
    junction_deviation: float = bounded(0.002, lo=0.0, doc="corner blending tolerance, m")
    smoothing_time: float = bounded(0.24, lo=0.0, hi=5.0,
                                    doc="total width of the cascaded moving averages that smooth the reference, s")
    approach_height: float = bounded(0.3, lo=0.0, doc="clearance above the part for approach and waiting, m")
    yaw: float = bounded(0.0, lo=-3.15, hi=3.15, doc="heading held while printing, rad")
    max_yaw_rate: float = bounded(0.5, lo=0.0, lo_open=True,
                                  doc="yaw rate limit of the planned turns of an actuated arm's plane, rad/s")
    max_yaw_acceleration: float = bounded(0.5, lo=0.0, lo_open=True,
                                          doc="yaw acceleration limit of those turns, rad/s^2")
    kx: float = bounded(16.0, lo=0.0, lo_open=True, doc="position gain per kg, 1/s^2")
    kv: float = bounded(8.0, lo=0.0, lo_open=True, doc="velocity gain per kg, 1/s")
    kR: float = bounded(300.0, lo=0.0, lo_open=True, doc="attitude gain per unit inertia, 1/s^2")
    kOmega: float = bounded(30.0, lo=0.0, lo_open=True, doc="angular-rate gain per unit inertia, 1/s")
    ki: float = bounded(0.0, lo=0.0, doc="integral gain on position error per kg, 1/s^3 (0: plain SE(3))")
    integral_limit: float = bounded(0.1, lo=0.0, doc="anti-windup bound on each integral component, m s")
    controller_rate_hz: float = bounded(100.0, lo=1.0, hi=10000.0)
    physics_rate_hz: float = bounded(500.0, lo=100.0, hi=100000.0)
    reference_rate_hz: float = bounded(500.0, lo=10.0, hi=100000.0,
                                       doc="grid on which the reference is built and interpolated")
