"""Settings of the learning environments: control mode, policy rate, residual scales, reward, episodes."""

from __future__ import annotations

from dataclasses import dataclass

from .schema import ConfigError, bounded, choice

#: how the batched vector env's world hands MuJoCo the rotors' wrench (sim.mjcf, ``env.batch_rotor_wrench``)
ROTOR_WRENCHES = ("collective", "sites")

#: the procedural structure families ``env.structures`` may name as ``family:<name>``
#: (built by :mod:`aerial_print_env.geometry.families`, which documents their size ranges)
STRUCTURE_FAMILIES = ("dome", "wall", "tower")
FAMILY_PREFIX = "family:"


@dataclass(frozen=True)
class EnvConfig:
    """How agents act on the simulator and how they are rewarded.

    Residual actions are a Box in [-1, 1]^6 per agent: the first three scale by
    ``residual_acceleration`` into an acceleration added to the SE(3) controller's desired one
    (world frame), the last three scale by ``residual_position`` into an offset of its position
    setpoint (world frame). A zero action reproduces the classical controller exactly.

    ``error_filter_s`` and ``observe_previous_action`` add memory to the observation (a filtered
    nozzle error estimates a slowly varying bias such as the steady wind, which one noisy
    snapshot cannot); they change only what the agent sees, never the rollout of a given action.
    With ``error_filter_reference = "commanded"`` the filtered error is taken from where the
    residual asked the nozzle to be, so it shows the disturbance the controller leaves whatever the
    policy already corrects (a disturbance observer), not the remaining error.
    """

    control_mode: str = choice("classical", ("classical", "residual"))
    policy_rate_hz: float = bounded(50.0, lo=0.1, hi=10000.0)
    residual_acceleration: float = bounded(2.0, lo=0.0, hi=50.0, doc="m/s^2 at action +-1")
    residual_position: float = bounded(0.02, lo=0.0, hi=1.0, doc="m at action +-1")
    action_out_of_bounds: str = choice("raise", ("raise", "clip"),
                                       doc="actions outside [-1, 1]: error, or clip; NaN always raises")
    lookahead_points: int = bounded(5, lo=0, hi=100, doc="future reference points in the observation")
    lookahead_dt: float = bounded(0.1, lo=0.0, lo_open=True, doc="time between them, s")
    error_filter_s: float = bounded(0.0, lo=0.0, hi=100.0,
                                    doc="time constant of the low-pass filtered nozzle error observed"
                                        " after the base fields, s (0: not observed)")
    error_filter_reference: str = choice("plan", ("plan", "commanded", "setpoint"),
                                         doc="what the filtered error is measured from: the planned nozzle, the"
                                             " planned nozzle moved by the residual (setpoint offset, and the"
                                             " acceleration over kx), or moved by the setpoint offset alone (an"
                                             " acceleration residual that cancels a force: se3_fob)")
    observe_previous_action: bool = False  # the last action taken (6 values) observed after the base fields
    observe_disturbance: bool = False  # the last tick's external force per kg (sim.force_sensor), body frame
    residual_base: str = choice("none", ("none", "observer", "force_observer", "force_observer_tick"),
                                doc="what a zero action flies: the SE(3) law ('none'), SE(3) with the nozzle"
                                    " disturbance observer ('observer', se3_dob's rule inside the env: the"
                                    " setpoint offset by minus the filtered commanded nozzle error), or that"
                                    " with the observed external force fed forward ('force_observer', se3_fob's"
                                    " rule: the last policy step's mean force; 'force_observer_tick',"
                                    " se3_fob_tick's: the last controller tick's force, refreshed every tick),"
                                    " which the action then corrects")
    residual_filter_s: float = bounded(0.0, lo=0.0, hi=100.0,
                                       doc="time constant of a first-order low-pass on the residual the controller"
                                           " receives, s (0: applied as given; envs.action_shaping)")
    reward_deviation: float = bounded(1.0, lo=0.0,
                                      doc="weight of the material laid in a step, scored by its deviation / bead"
                                          " width, per planned material of the step")
    reward_tracking: float = bounded(1.0, lo=0.0,
                                     doc="weight of the nozzle's distance to its reference / bead width, every"
                                         " step the reference extrudes (a step without beads is not free)")
    reward_progress: float = bounded(1.0, lo=0.0,
                                     doc="weight of the planned path the material laid stands for / bead"
                                         " width, less the farther it lies from its move")
    within_mm: tuple[float, ...] = bounded((1.0, 2.5), lo=0.0, lo_open=True,
                                           doc="tolerances of the within_<x>mm metrics (share of material), mm")
    coverage_mm: float = bounded(2.5, lo=0.0, lo_open=True,
                                 doc="deviation up to which material counts as covering its planned path, mm")
    reward_action_rate: float = bounded(0.0, lo=0.0,
                                        doc="weight of the squared change of the action from the last policy step,"
                                            " mean over its 6 values (a chattering policy pays; 0: off)")
    crash_penalty: float = bounded(100.0, lo=0.0)
    bead_spacing: float = bounded(0.5, lo=0.05, hi=2.0, doc="distance between bead centres / bead width")
    max_episode_s: float = bounded(0.0, lo=0.0, doc="cap on simulated seconds per episode (0: none)")
    time_limit_factor: float = bounded(1.5, lo=1.0, doc="truncate at this factor times the planned makespan")
    start: str = choice("beginning", ("beginning", "layer", "segment"),
                        doc="single-UAV env: start at the first move, a random layer or a random extrusion segment")
    chunk: int = bounded(-1, lo=-1, doc="single-UAV env: chunk to print (-1: drawn per reset)")
    cache_dir: str = bounded("", doc="planning/slicing cache; '' means $AERIAL_PRINT_CACHE or"
                                      " ~/.cache/aerial_print_env")
    record_hz: float = bounded(10.0, lo=0.0, hi=1000.0,
                               doc="fleet prints: UAV poses and arms recorded for the viewer (poses.npz) this many"
                                   " times per simulated second (0: not recorded)")
    viewer_port: int = bounded(8080, lo=0, hi=65535, doc="render_mode='human': the live view's port on 127.0.0.1"
                                                         " (0: any free one)")
    render_width: int = bounded(640, lo=16, hi=4096)
    render_height: int = bounded(480, lo=16, hi=4096)
    batch_rotor_wrench: str = choice("collective", ROTOR_WRENCHES,
                                     doc="batched vector env: how its world hands each rotor's thrust and torque"
                                         " to MuJoCo: one thrust actuator per UAV and the rotors' torques"
                                         " ('collective': the same wrench, to rounding; each lane is the single"
                                         " env's to 1e-9, 1e-7 in windy, and the world steps faster) or a site"
                                         " per rotor as every other world ('sites': each lane the single env's"
                                         " bit for bit)")
    structures: tuple[str, ...] = bounded((), doc="single-UAV env: structures drawn per reset, each a built-in mesh"
                                                  " name, a mesh file (STL/OBJ/PLY, in mesh_units) or a family"
                                                  " 'family:dome', 'family:wall', 'family:tower' (random size);"
                                                  " empty: the config's mesh (or plan) alone")
    scenarios: tuple[str, ...] = bounded((), doc="single-UAV env: named scenarios (or scenario YAML files) drawn"
                                                 " uniformly per reset, each over the config (its settings replace"
                                                 " the config's, those it does not name stay, such as"
                                                 " wind.random_heading); empty: the config's scenario alone")
    structure_pool: int = bounded(8, lo=1, hi=4096, doc="built structures' assets kept in memory (least recently"
                                                        " used evicted; the disk cache keeps more)")
    structure_variants: int = bounded(0, lo=0, hi=10**9,
                                      doc="distinct structures per family, drawn by index so that they repeat and"
                                          " the caches serve them (0: new dimensions every reset)")

    def __post_init__(self) -> None:
        seen: set[str] = set()
        for i, entry in enumerate(self.structures):
            key = f"config key 'env.structures[{i}]'"
            if not isinstance(entry, str) or not entry.strip():
                raise ConfigError(f"{key} must be a built-in name, a mesh file or 'family:<name>', got {entry!r}")
            if entry.startswith(FAMILY_PREFIX) and entry[len(FAMILY_PREFIX):] not in STRUCTURE_FAMILIES:
                raise ConfigError(f"{key} = {entry!r} names no structure family (known:"
                                  f" {', '.join(FAMILY_PREFIX + f for f in STRUCTURE_FAMILIES)})")
            if entry in seen:
                raise ConfigError(f"{key} = {entry!r} is listed twice")
            seen.add(entry)
        for i, entry in enumerate(self.scenarios):
            if not isinstance(entry, str) or not entry.strip():
                raise ConfigError(f"config key 'env.scenarios[{i}]' must be a scenario name or YAML file,"
                                  f" got {entry!r}")
            if entry in self.scenarios[:i]:
                raise ConfigError(f"config key 'env.scenarios[{i}]' = {entry!r} is listed twice")
        observed = self.error_filter_s > 0 and self.error_filter_reference in ("commanded", "setpoint")
        if self.residual_base in ("force_observer", "force_observer_tick") and not (
                self.error_filter_s > 0 and self.error_filter_reference == "setpoint" and self.observe_disturbance):
            raise ConfigError(f"config key 'env.residual_base' = {self.residual_base!r} needs the filtered nozzle error"
                              " measured from the setpoint offset and the external force: env.error_filter_s > 0"
                              f" (got {self.error_filter_s!r}), env.error_filter_reference = 'setpoint' (got"
                              f" {self.error_filter_reference!r}) and env.observe_disturbance = true (got"
                              f" {self.observe_disturbance!r})")
        if self.residual_base == "force_observer_tick" and not self.residual_acceleration > 0:
            raise ConfigError("config key 'env.residual_base' = 'force_observer_tick' feeds the force forward"
                              " within env.residual_acceleration, which must be > 0, got"
                              f" {self.residual_acceleration!r}")
        if self.residual_base == "observer" and not observed:
            raise ConfigError("config key 'env.residual_base' = 'observer' needs the filtered, commanded-referenced"
                              f" nozzle error: env.error_filter_s > 0 (got {self.error_filter_s!r}) and"
                              f" env.error_filter_reference = 'commanded' (got {self.error_filter_reference!r})")
