"""The fleet: how many UAVs, how much material each carries, and their airframe, arm and extruder."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .schema import bounded, choice, nested

LITRE = 1e-3  # m^3
GRAVITY = 9.81  # m/s^2: the one value (flight.params and the MJCF read it from here)


#: density of each material preset, kg per m^3 of printed bead (what a UAV carries per m^3 it lays):
#:
#: - ``generic``: 1000, the library's reference material (water's density), the default, kept so that
#:   every figure measured before the presets existed holds.
#: - ``pu_foam``: 32, expanding polyurethane foam, as printed in aerial AM (Zhang et al., "Aerial
#:   additive manufacturing with multiple autonomous robots", Nature 609, 2022: a 2.05 m cylinder of
#:   rapid-curing insulation foam; Stamatopoulos et al., arXiv:2502.20549, 2025: foam from a pressurised
#:   canister). The density is the cured foam's: closed-cell "two-pound" spray foam is about
#:   2 lb/ft^3 = 32 kg/m^3 (open-cell 8-22 kg/m^3, buildingscience.com glossary), from a liquid that
#:   expands 35-50 times, so a tank of ``capacity_l`` litres stands for that much printed foam.
#: - ``cementitious``: 2000, a fresh cement mortar (normal-weight mortars and concretes are about
#:   2000-2400 kg/m^3; Zhang et al. 2022 printed a structural cementitious mix), the light end.
#: - ``clay``: 1800, a wet printable clay or earth paste (moist clay soils are about 1700-2000 kg/m^3).
#: - ``custom``: ``material_density`` says.
MATERIAL_DENSITY: dict[str, float] = {"generic": 1000.0, "pu_foam": 32.0, "cementitious": 2000.0, "clay": 1800.0}
MATERIALS = (*MATERIAL_DENSITY, "custom")


@dataclass(frozen=True)
class ExtruderConfig:
    """The extruder head and its material: the head's geometry limits the cut slope (phi_extr =
    arctan(h / l)); the material's density turns the tank's volume into mass.

    The tank's volume ``fleet.capacity_l`` is the user's setting (litres of printed bead); its mass
    follows the density (``density * capacity``), and the fleet refuses a load its rotors cannot lift
    (``fleet.min_thrust_to_weight``).
    """

    nozzle_height: float = bounded(0.04, lo=0.0, lo_open=True, doc="h: nozzle tip to head face, m")
    head_half_length: float = bounded(0.03, lo=0.0, lo_open=True, doc="l: nozzle axis to head side, m")
    material: str = choice("generic", MATERIALS, doc="a density preset (MATERIAL_DENSITY) or custom")
    material_density: float | None = bounded(None, lo=0.0, lo_open=True,
                                             doc="kg/m^3 of the printed material, with material: custom only")

    def __post_init__(self) -> None:
        from .schema import ConfigError

        if self.material == "custom" and self.material_density is None:
            raise ConfigError("config key 'fleet.extruder.material_density' is needed with material: custom"
                              f" (the presets: {', '.join(f'{k} {v:g}' for k, v in MATERIAL_DENSITY.items())}"
                              " kg/m^3)")
        if self.material != "custom" and self.material_density is not None:
            raise ConfigError(f"config key 'fleet.extruder.material_density' ({self.material_density!r}) is only"
                              f" read with material: custom; material: {self.material} is"
                              f" {MATERIAL_DENSITY.get(self.material, float('nan')):g} kg/m^3")

    @property
    def density(self) -> float:
        """The printed material's density, kg/m^3: the preset's, or ``material_density`` for custom."""
        if self.material == "custom":
            return float(self.material_density)  # type: ignore[arg-type]
        return MATERIAL_DENSITY[self.material]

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


#: ISA sea-level air density, kg/m^3: the rotors' rated static thrust is at this density
AIR_DENSITY_ISA = 1.225
#: speed of sound at ISA sea level, m/s, and the largest propeller tip Mach number allowed: above
#: about 0.7 compressibility losses set in and a static thrust coefficient no longer holds
SPEED_OF_SOUND = 340.3
MAX_TIP_MACH = 0.7


@dataclass(frozen=True)
class UAVConfig:
    """A quadrotor airframe in X configuration whose rotor thrust follows from its propellers.

    Each rotor's thrust limit is the propeller's static thrust at its top speed,
    ``T = C_T rho n^2 D^4`` (n in rev/s, D = 2 ``rotor_radius``, rho the ISA sea-level 1.225 kg/m^3).
    ``C_T = 0.11`` is the UIUC propeller database's static figure for a small low-pitch propeller
    (GWS 9x5: C_T = 0.109919 at 6,397 rpm, the value AirSim's RotorParams.hpp uses; multirotor
    propellers measure 0.10-0.12 static, Deters, Kleinke & Selig, AIAA 2017-3743).

    The default build, checked: a 650-class frame (0.60 m motor to motor across the diagonal) with
    15-inch propellers (r = 0.19 m, adjacent discs 0.044 m apart) at up to 7,500 rpm (tip speed
    149 m/s, Mach 0.44): 0.11 x 1.225 x 125^2 x 0.38^4 = 43.9 N per rotor. At full tank (4 L of the
    generic 1000 kg/m^3 material) it weighs 2.5 + 0.3 tank + 4.0 material + 0.3 arm = 7.1 kg
    (69.7 N) against 4 x 43.9 N, a thrust-to-weight ratio of 2.5 (5.7 with the tank empty); the
    fleet refuses a load below ``fleet.min_thrust_to_weight`` (1.5): at most 8.8 L of the generic
    material or 4.4 L of the cementitious mix. The inertia is consistent with four 0.2 kg motors on
    0.30 m arms plus the core (within 20 %).
    """

    mass: float = bounded(2.5, lo=0.0, lo_open=True, doc="body mass without arm, tank or material, kg")
    inertia: tuple[float, float, float] = bounded((0.06, 0.06, 0.1), lo=0.0, lo_open=True, doc="kg m^2")
    rotor_arm: float = bounded(0.30, lo=0.0, lo_open=True, doc="centre to rotor axis, m")
    rotor_radius: float = bounded(0.19, lo=0.0, lo_open=True, doc="propeller radius, m")
    thrust_coefficient: float = bounded(0.11, lo=0.0, lo_open=True, hi=0.3,
                                        doc="static C_T of T = C_T rho n^2 D^4 (n in rev/s, D the diameter)")
    max_rotor_rpm: float = bounded(7500.0, lo=0.0, lo_open=True, doc="the rotors' top speed, rev/min")
    torque_coefficient: float = bounded(0.016, lo=0.0, doc="yaw reaction torque per newton of thrust, m")
    motor_time_constant: float = bounded(0.0, lo=0.0, doc="first-order motor lag, s (0: none)")
    tank_mass: float = bounded(0.3, lo=0.0, doc="empty tank, kg")

    def __post_init__(self) -> None:
        from .schema import ConfigError

        gap = math.sqrt(2.0) * self.rotor_arm - 2.0 * self.rotor_radius
        if self.rotor_arm > 0 and gap < 0:
            raise ConfigError(
                f"config key 'fleet.uav.rotor_radius' ({self.rotor_radius:g} m): adjacent propeller discs of an X"
                f" frame with rotor_arm {self.rotor_arm:g} m overlap by {-gap:.3f} m (their axes are"
                f" {math.sqrt(2.0) * self.rotor_arm:.3f} m apart); the radius may be at most"
                f" {self.rotor_arm / math.sqrt(2.0):.3f} m")
        if self.rotor_radius > 0 and self.tip_mach > MAX_TIP_MACH:
            raise ConfigError(
                f"config key 'fleet.uav.max_rotor_rpm' ({self.max_rotor_rpm:g}): the propeller tips (r ="
                f" {self.rotor_radius:g} m) would reach Mach {self.tip_mach:.2f} > {MAX_TIP_MACH}, where the static"
                " thrust coefficient no longer holds")

    @property
    def size(self) -> float:
        """Half the UAV's span: rotor arm plus propeller radius, m."""
        return self.rotor_arm + self.rotor_radius

    @property
    def max_rotor_thrust(self) -> float:
        """Each rotor's static thrust at ``max_rotor_rpm``: C_T rho n^2 D^4, N."""
        n = self.max_rotor_rpm / 60.0
        return self.thrust_coefficient * AIR_DENSITY_ISA * n * n * (2.0 * self.rotor_radius) ** 4

    @property
    def tip_mach(self) -> float:
        """The propeller tip speed at ``max_rotor_rpm`` over the speed of sound."""
        return 2.0 * math.pi * self.rotor_radius * self.max_rotor_rpm / 60.0 / SPEED_OF_SOUND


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
    min_thrust_to_weight: float = bounded(1.5, lo=1.0, lo_open=True,
                                          doc="the least four rotors' thrust over the weight with a full tank")

    def __post_init__(self) -> None:
        from .schema import ConfigError

        if len(self.capacity_l) not in (1, self.count):
            raise ConfigError(
                f"config key 'fleet.capacity_l' must hold 1 or fleet.count={self.count} values,"
                f" got {len(self.capacity_l)}"
            )
        self._check_thrust_to_weight(ConfigError)

    def full_mass(self, capacity_m3: float) -> dict[str, float]:
        """The mass of a UAV with a full tank of ``capacity_m3``, by part (kg): body, tank, material,
        arm (the composition :class:`aerial_print_env.flight.params.VehicleParams` uses)."""
        return {"body": self.uav.mass, "tank": self.uav.tank_mass, "material": self.extruder.density * capacity_m3,
                "arm": self.arm.mass}

    def _check_thrust_to_weight(self, error: type[Exception]) -> None:
        """Refuse a fleet whose most loaded UAV, tank full, has a thrust-to-weight ratio below
        ``min_thrust_to_weight``, naming the figures and what would make it fly."""
        cap = max(self.capacity_l) * LITRE
        parts = self.full_mass(cap)
        mass = sum(parts.values())
        thrust = 4.0 * self.uav.max_rotor_thrust
        ratio = thrust / (mass * GRAVITY)
        if ratio >= self.min_thrust_to_weight:
            return
        ext, u = self.extruder, self.uav
        dry = mass - parts["material"]
        most = (thrust / (self.min_thrust_to_weight * GRAVITY) - dry) / ext.density / LITRE
        carry = (f"a smaller tank (fleet.capacity_l at most {most:.2f} L of {ext.material})" if most > 0
                 else "no tank at all would do (the airframe alone is too heavy)")
        raise error(
            f"config key 'fleet.min_thrust_to_weight': the airframe cannot carry its full tank: thrust-to-weight"
            f" {ratio:.2f} < {self.min_thrust_to_weight:g}, 4 x {u.max_rotor_thrust:.1f} N = {thrust:.1f} N"
            f" (C_T {u.thrust_coefficient:g}, r = {u.rotor_radius:g} m at {u.max_rotor_rpm:g} rpm) against"
            f" {mass:.2f} kg = {mass * GRAVITY:.1f} N: body {parts['body']:g} + tank {parts['tank']:g} + material"
            f" {parts['material']:.2f} ({max(self.capacity_l):g} L of {ext.material} at {ext.density:g} kg/m^3)"
            f" + arm {parts['arm']:g} kg. Choose {carry}, a lighter material (fleet.extruder.material), or a"
            " bigger airframe (fleet.uav.rotor_radius, max_rotor_rpm: rotor thrust C_T rho n^2 D^4)")

    @property
    def thrust_to_weight(self) -> float:
        """Four rotors' thrust over the weight of the most loaded UAV with its tank full."""
        return 4.0 * self.uav.max_rotor_thrust / (sum(self.full_mass(max(self.capacity_l) * LITRE).values()) * GRAVITY)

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
