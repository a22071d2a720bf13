"""The fleet: how many UAVs, how much material each carries, and their airframe, arm and extruder."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .schema import bounded, choice, nested

LITRE = 1e-3  # m^3


@dataclass(frozen=True)
class ExtruderConfig:
    """The extruder head: its geometry limits the cut slope (phi_extr = arctan(h / l))."""

    nozzle_height: float = bounded(0.04, lo=0.0, lo_open=True, doc="h: nozzle tip to head face, m")
    head_half_length: float = bounded(0.03, lo=0.0, lo_open=True, doc="l: nozzle axis to head side, m")
    material_density: float = bounded(1000.0, lo=0.0, lo_open=True, doc="kg/m^3 of the printed material")

    @property
    def phi_extr(self) -> float:
        """The extruder-collision slope limit arctan(h / l), radians."""
        return math.atan2(self.nozzle_height, self.head_half_length)


@dataclass(frozen=True)
class ArmConfig:
    """The arm below the body: a link of length l_ex to a joint, then l_g from the joint to the nozzle.

    With ``mode: actuated`` the joint follows the G-code's tool axis (see
    :mod:`aerial_print_env.flight.arm`): ``joint_range`` bounds the joint angle a tool axis may ask
    for (a tool axis further from the vertical is refused), ``max_rate`` and ``max_acceleration``
    bound the planned joint transitions between moves. ``tilt`` is the angle held by the rigid and
    passive arms and the actuated arm's rest angle (on the pad and in transit).
    """

    length_to_joint: float = bounded(0.25, lo=0.0, doc="l_ex, body origin to joint along -z_body, m")
    length_to_nozzle: float = bounded(0.20, lo=0.0, lo_open=True, doc="l_g, joint to nozzle tip, m")
    mode: str = choice("rigid", ("rigid", "passive", "actuated"))
    tilt: float = bounded(0.0, lo=-math.pi / 2, hi=math.pi / 2, doc="joint angle theta held, rad")
    stiffness: float = bounded(2.0, lo=0.0, doc="passive joint spring, N m/rad")
    damping: float = bounded(0.05, lo=0.0, doc="passive joint damper, N m s/rad")
    servo_kp: float = bounded(50.0, lo=0.0, doc="actuated joint position gain, N m/rad")
    mass: float = bounded(0.3, lo=0.0, doc="arm and extruder mass (at the nozzle end), kg")
    joint_range: float = bounded(math.radians(75.0), lo=0.0, hi=math.pi / 2,
                                 doc="largest |theta| a tool axis may ask of the actuated joint, rad")
    max_rate: float = bounded(0.5, lo=0.0, lo_open=True, doc="joint rate limit of planned transitions, rad/s")
    max_acceleration: float = bounded(0.5, lo=0.0, lo_open=True,
                                      doc="joint acceleration limit of planned transitions, rad/s^2")


@dataclass(frozen=True)
class UAVConfig:
    """A quadrotor airframe in X configuration.

    Defaults, checked: at full tank (4 L at 1000 kg/m^3) the UAV weighs 2.5 + 0.3 tank + 4.0
    material + 0.3 arm = 7.1 kg (69.7 N) against 4 x 35 N, a thrust-to-weight ratio of 2.0 (hover
    at half throttle; 4.6 with the tank empty), the usual minimum for agile control; the flight
    stack refuses a fleet below 1.1 (it could not hover with its tank full). The inertia is
    consistent with four 0.2 kg motors on 0.30 m arms plus the core (within 20 %). Caveat: 35 N
    is beyond a 12-inch (r = 0.15 m) multirotor propeller (about 20 N at its rated ~8,500 rpm);
    a physical build needs about 13.5-inch propellers (r = 0.17 m). The radius is kept at 0.15 m
    here because the planner's separation distance is derived from it.
    """

    mass: float = bounded(2.5, lo=0.0, lo_open=True, doc="body mass without arm, tank or material, kg")
    inertia: tuple[float, float, float] = bounded((0.06, 0.06, 0.1), lo=0.0, lo_open=True, doc="kg m^2")
    rotor_arm: float = bounded(0.30, lo=0.0, lo_open=True, doc="centre to rotor axis, m")
    rotor_radius: float = bounded(0.15, lo=0.0, lo_open=True, doc="propeller radius, m")
    max_rotor_thrust: float = bounded(35.0, lo=0.0, lo_open=True, doc="N per rotor")
    torque_coefficient: float = bounded(0.016, lo=0.0, doc="yaw reaction torque per newton of thrust, m")
    motor_time_constant: float = bounded(0.0, lo=0.0, doc="first-order motor lag, s (0: none)")
    tank_mass: float = bounded(0.3, lo=0.0, doc="empty tank, kg")

    @property
    def size(self) -> float:
        """Half the UAV's span: rotor arm plus propeller radius, m."""
        return self.rotor_arm + self.rotor_radius


@dataclass(frozen=True)
class FleetConfig:
    """The UAVs, their material and their home pads."""

    count: int = bounded(8, lo=1, hi=64)
    capacity_l: tuple[float, ...] = bounded((4.0,), lo=0.0, lo_open=True,
                                            doc="material per UAV in litres; one value for all, or one per UAV")
    uav: UAVConfig = nested(UAVConfig)
    arm: ArmConfig = nested(ArmConfig)
    extruder: ExtruderConfig = nested(ExtruderConfig)
    pad_radius: float = bounded(1.5, lo=0.0, doc="home pads on a circle of this radius around the site, m")
    safety_margin: float = bounded(0.2, lo=0.0, doc="extra clearance between concurrently printing UAVs, m")

    def __post_init__(self) -> None:
        if len(self.capacity_l) not in (1, self.count):
            from .schema import ConfigError

            raise ConfigError(
                f"config key 'fleet.capacity_l' must hold 1 or fleet.count={self.count} values,"
                f" got {len(self.capacity_l)}"
            )

    @property
    def capacities_m3(self) -> tuple[float, ...]:
        """Each UAV's material capacity, m^3."""
        caps = self.capacity_l * self.count if len(self.capacity_l) == 1 else self.capacity_l
        return tuple(c * LITRE for c in caps)

    @property
    def total_capacity_m3(self) -> float:
        return float(sum(self.capacities_m3))

    def pad_positions(self) -> tuple[tuple[float, float, float], ...]:
        """Home pad of each UAV, evenly spaced on a circle around the origin, m."""
        return tuple(
            (
                self.pad_radius * math.cos(2 * math.pi * i / self.count),
                self.pad_radius * math.sin(2 * math.pi * i / self.count),
                0.0,
            )
            for i in range(self.count)
        )

    @classmethod
    def uniform(cls, count: int, capacity_l: float, **kwargs: object) -> "FleetConfig":
        """N UAVs carrying L litres each (the CLI's ``--fleet NxL``)."""
        return cls(count=count, capacity_l=(float(capacity_l),), **kwargs)  # type: ignore[arg-type]
