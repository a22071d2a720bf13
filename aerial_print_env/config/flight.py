"""Settings of the flight stack: trajectory limits, SE(3) gains, rates."""

from __future__ import annotations

from dataclasses import dataclass

from .schema import bounded


@dataclass(frozen=True)
class FlightConfig:
    """Reference generation and tracking control."""

    max_velocity: float = bounded(0.5, lo=0.0, lo_open=True, doc="m/s")
    max_acceleration: float = bounded(1.0, lo=0.0, lo_open=True, doc="m/s^2")
    junction_deviation: float = bounded(0.002, lo=0.0, doc="corner blending tolerance, m")
    approach_height: float = bounded(0.3, lo=0.0, doc="clearance above the part for approach and waiting, m")
    kx: float = bounded(16.0, lo=0.0, lo_open=True, doc="position gain per kg, 1/s^2")
    kv: float = bounded(8.0, lo=0.0, lo_open=True, doc="velocity gain per kg, 1/s")
    kR: float = bounded(8.0, lo=0.0, lo_open=True, doc="attitude gain (scaled by inertia)")
    kOmega: float = bounded(2.5, lo=0.0, lo_open=True, doc="angular-rate gain (scaled by inertia)")
    ki: float = bounded(0.0, lo=0.0, doc="integral gain on position error (0: plain SE(3))")
    controller_rate_hz: float = bounded(250.0, lo=1.0, hi=10000.0)
    physics_rate_hz: float = bounded(500.0, lo=100.0, hi=100000.0)
