"""The simulated world's disturbances and failure limits: wind, sensor noise, arm, payload, motors.

A scenario is what changes between a ``nominal``, a ``disturbed``, a ``noisy`` and a ``windy`` run of the same
plan; every random part of it is drawn from the generator seeded by the environment's ``reset(seed)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .schema import ConfigError, bounded, choice, flag, nested


@dataclass(frozen=True)
class WindConfig:
    """Steady wind plus gusts, turned into an aerodynamic drag force on each UAV.

    The gust velocity is a first-order Gauss-Markov (Ornstein-Uhlenbeck) process per axis with
    standard deviation ``gust_std`` and correlation time ``gust_time_constant`` (``ou``), or the
    same process with the time constant of the first-order Dryden form, L / V with V the mean wind
    speed (at least 1 m/s) (``dryden``). ``gust_shared`` is the share of gust variance common to the
    whole fleet (1: one gust field for all UAVs, 0: independent gusts per UAV).

    For training that must not learn one wind by heart, ``random_heading`` turns the mean wind
    about the vertical by a heading drawn per episode, and ``mean_scale`` scales it by a factor
    drawn per episode (both uniform, from the episode's seed); by default the mean is as given.
    """

    mean: tuple[float, float, float] = bounded((0.0, 0.0, 0.0), lo=-50.0, hi=50.0,
                                               doc="steady wind velocity in the world frame, m/s")
    gust_model: str = choice("none", ("none", "ou", "dryden"))
    gust_std: tuple[float, float, float] = bounded((0.0, 0.0, 0.0), lo=0.0, hi=30.0,
                                                   doc="gust standard deviation per world axis, m/s")
    gust_time_constant: float = bounded(2.0, lo=0.0, lo_open=True, doc="OU correlation time, s")
    gust_length_scale: float = bounded(20.0, lo=0.0, lo_open=True, doc="Dryden turbulence scale L, m")
    gust_shared: float = bounded(0.5, lo=0.0, hi=1.0, doc="share of gust variance common to the fleet")
    drag_area: float = bounded(0.08, lo=0.0, doc="C_d * A of one UAV's body (frame, tank, motors), m^2; the"
                                                 " arm and extruder are scenario.aero's")
    air_density: float = bounded(1.225, lo=0.0, doc="kg/m^3")
    random_heading: bool = False  # turn the mean about +z by a heading drawn uniformly in [0, 2 pi) per episode
    mean_scale: tuple[float, float] = bounded((1.0, 1.0), lo=0.0, hi=10.0,
                                              doc="scale the mean by a factor drawn uniformly in [lo, hi] per episode")

    def __post_init__(self) -> None:
        if len(self.mean_scale) != 2 or self.mean_scale[0] > self.mean_scale[1]:
            raise ConfigError(f"config key 'scenario.wind.mean_scale' must be [lo, hi] with lo <= hi,"
                              f" got {list(self.mean_scale)!r}")


@dataclass(frozen=True)
class AeroConfig:
    """The fleet's shared air (:mod:`aerial_print_env.sim.aero`): rotor downwash, rotor drag, and
    the wind load on the arm and extruder. Each effect has its own switch; all off is the older
    model (bluff-body drag of the body alone, ``wind.drag_area``). Downwash is on by default; rotor
    drag and the arm load are on in the ``windy`` scenario and off by default, because the classical
    controllers do not compensate rotor drag yet (README, Known limits): the published nominal,
    disturbed and noisy figures are measured without them.

    - Downwash: each UAV's wake is an actuator-disc slipstream (momentum theory: v_h = sqrt(T / 2
      rho A) at the disc, A the total disc area of the 4 rotors, 2 v_h far below), becoming a round
      turbulent jet (Gaussian profile, half-width ``jet_spread`` times the depth, carrying the
      thrust as momentum flux) where its centreline speed falls below the slipstream's. Sources:
      Leishman, Principles of Helicopter Aerodynamics (2006), ch. 2; Pope, Turbulent Flows (2000),
      sec. 5.1, spreading rate 0.094 of Hussein, Capp & George (1994); the jet model of
      multirotor downwash as in Jain, Fortmuller & Mueller (2019).
    - Rotor drag (H-force and blade flapping): per rotor ``rotor_drag_factor`` times the rotor's
      momentum-theory mass flow rho A_r v_h times the airspeed in the rotor plane; the factor is
      RotorPy's AscTec Hummingbird k_d / sqrt(k_eta) made dimensionless (Folk et al. 2023).
    - Arm load: the arm link below the joint (a cylinder, cross-flow drag of the airspeed normal
      to it, Hoerner 1965) and the extruder head (a bluff body) at their own airspeed.
    """

    downwash: bool = flag(True, doc="other UAVs' rotor wakes blow on each UAV's body, arm and nozzle")
    rotor_drag: bool = flag(False, doc="airspeed-proportional rotor drag (H-force, blade flapping); on in windy")
    arm_load: bool = flag(False, doc="wind load on the arm link and the extruder head, on the arm body; on in windy")
    jet_spread: float = bounded(0.094, lo=0.0, lo_open=True, hi=1.0,
                                doc="far-wake jet half-width per metre of depth (Hussein et al. 1994)")
    jet_edge: float = bounded(3.0, lo=0.5, hi=10.0,
                              doc="the far jet is cut at this many half-widths from its axis (2^-9 at 3)")
    rotor_drag_factor: float = bounded(0.36, lo=0.0, hi=5.0,
                                       doc="rotor drag / (rotor mass flow rho A v_h x in-plane airspeed), -;"
                                           " 0.36: RotorPy's Hummingbird (k_d 1.19e-4, k_eta 5.57e-6, r 0.1 m)")
    arm_link_diameter: float = bounded(0.016, lo=0.0, hi=0.5, doc="the arm link's diameter, m")
    arm_link_cd: float = bounded(1.2, lo=0.0, hi=3.0,
                                 doc="cross-flow drag coefficient of the link (circular cylinder, subcritical Re)")
    extruder_drag_area: float = bounded(0.0025, lo=0.0, hi=1.0,
                                        doc="C_d * A of the extruder head, m^2 (a 6 x 4 cm block, C_d 1.05)")

    @property
    def enabled(self) -> bool:
        """Whether any effect is on (off: the simulator keeps the body-drag-only model)."""
        return self.downwash or self.rotor_drag or self.arm_load


@dataclass(frozen=True)
class NoiseConfig:
    """White Gaussian noise on the state that the controller and the agents measure (not on physics)."""

    position_std: float = bounded(0.0, lo=0.0, hi=1.0, doc="body position, m")
    velocity_std: float = bounded(0.0, lo=0.0, hi=10.0, doc="body velocity, m/s")
    attitude_std: float = bounded(0.0, lo=0.0, hi=1.0, doc="small rotation about a random axis, rad")
    angular_velocity_std: float = bounded(0.0, lo=0.0, hi=10.0, doc="body rates, rad/s")
    arm_angle_std: float = bounded(0.0, lo=0.0, hi=1.0, doc="arm joint angle, rad")
    arm_rate_std: float = bounded(0.0, lo=0.0, hi=10.0, doc="arm joint rate, rad/s")
    acceleration_std: float = bounded(0.0, lo=0.0, hi=100.0,
                                      doc="the force sensor's external force per kg, white, each controller tick"
                                          " (a policy step's mean: this / sqrt(ticks)), m/s^2")
    acceleration_bias_std: float = bounded(0.0, lo=0.0, hi=100.0,
                                           doc="its constant bias per UAV and episode, body frame (accelerometer"
                                               " bias and thrust-model error left after calibration), m/s^2")


@dataclass(frozen=True)
class FailureConfig:
    """When a UAV counts as failed: the limits of the site and of its attitude."""

    site_radius: float = bounded(8.0, lo=0.0, lo_open=True,
                                 doc="horizontal distance from the origin, m; the simulator widens it to the"
                                     " pads' circle plus two UAV spans and 1 m when the pads lie farther out")
    ceiling: float = bounded(8.0, lo=0.0, lo_open=True, doc="highest allowed body altitude, m")
    max_tilt_deg: float = bounded(75.0, lo=0.0, hi=180.0, lo_open=True, doc="body z axis to world z, deg")
    ground_penetration: float = bounded(0.01, lo=0.0, doc="how far the nozzle tip may sink below the ground, m")
    ground_drop: float = bounded(0.02, lo=0.0,
                                 doc="a nozzle on the ground this far below its reference has fallen, m")


@dataclass(frozen=True)
class SupportConfig:
    """How fresh material settles under gravity (:mod:`aerial_print_env.sim.support`).

    A bead is supported when at least ``min_fraction`` of its footprint (a disc of the bead width)
    has material (the ground, the part printed before, earlier beads) whose top lies within
    ``tolerance`` layer heights below the bead's bottom; otherwise it falls onto the highest
    material below it and counts as unsupported.
    """

    tolerance: float = bounded(0.5, lo=0.0, lo_open=True, doc="largest fall of a supported bead / layer height")
    min_fraction: float = bounded(0.25, lo=0.0, hi=1.0, lo_open=True,
                                  doc="share of the bead's footprint that must rest on material")


@dataclass(frozen=True)
class ScenarioConfig:
    """Everything that perturbs the nominal print: wind, noise, arm, payload, motor lag, failure limits,
    how the material settles (support), and the aerodynamics of the shared air (aero)."""

    name: str = "nominal"
    wind: WindConfig = nested(WindConfig)
    noise: NoiseConfig = nested(NoiseConfig)
    failure: FailureConfig = nested(FailureConfig)
    support: SupportConfig = nested(SupportConfig)
    aero: AeroConfig = nested(AeroConfig)
    arm_mode: str = choice("fleet", ("fleet", "rigid", "passive", "actuated"),
                           doc="'fleet' keeps fleet.arm.mode; otherwise it overrides it")
    payload_mass_falls: bool = True
    motor_time_constant: float = bounded(0.0, lo=0.0, hi=1.0,
                                         doc="first-order lag on rotor thrust, s (0: fleet.uav's value)")

    def __post_init__(self) -> None:
        if not self.name:
            raise ConfigError("config key 'scenario.name' must not be empty, got ''")
        if self.wind.gust_model != "none" and not any(s > 0 for s in self.wind.gust_std):
            raise ConfigError(
                f"config key 'scenario.wind.gust_std' must be positive on some axis when"
                f" gust_model={self.wind.gust_model!r}, got {self.wind.gust_std!r}"
            )
        if not math.isfinite(sum(self.wind.mean)):
            raise ConfigError(f"config key 'scenario.wind.mean' must be finite, got {self.wind.mean!r}")

    def effective_arm_mode(self, fleet_mode: str) -> str:
        """The arm mode to simulate: the scenario's override, or the fleet's own."""
        return fleet_mode if self.arm_mode == "fleet" else self.arm_mode

    def effective_motor_time_constant(self, fleet_value: float) -> float:
        """The motor lag to simulate: the scenario's value when set, otherwise the airframe's."""
        return self.motor_time_constant if self.motor_time_constant > 0 else fleet_value
