"""The fleet simulator: one MuJoCo world, the SE(3) controller in the loop, a task graph as the episode.

``FleetSim(config, graph, tracks, meshes)`` builds one model with every UAV
(:func:`aerial_print_env.sim.mjcf.fleet_mjcf`, with the scenario's arm mode and motor lag, the
chunk meshes drawn faintly) and runs it in three nested rates: physics at
``flight.physics_rate_hz`` (``mj_step`` with ``nstep``, no Python per physics step), the
controller at ``flight.controller_rate_hz`` (one vectorised call for the fleet), and the caller's
step at ``env.policy_rate_hz``. Per controller tick: read the state of all UAVs from
``qpos``/``qvel``, add the sensor noise, look up every UAV's reference in the track pool (one
gather), add the residual, compute the rotor thrusts, apply the aerodynamic loads as external
forces (:mod:`aerial_print_env.sim.aero`: the body's drag and rotor drag at the wind plus the other
UAVs' downwash, the wind load on the arm body; the body drag alone with ``scenario.aero`` off),
pin the docked and the failed UAVs, and step the physics. Per step: lay the beads of the nozzle
path (:class:`~aerial_print_env.sim.deposition.Deposition`), empty the tanks, detect failures
(collision spheres, flips, leaving the site: at 10 Hz; a non-finite state: every step), and let
the :class:`~aerial_print_env.sim.mission.Mission` move UAVs to their next phase. Failures are
detected geometrically, so MuJoCo's contact detection is off (``fleet_mjcf(contacts=False)``):
docked UAVs are held on their pads kinematically, and wrecks are held where they came to rest.

Speed: each controller tick is three compiled calls around ``mj_step``
(:mod:`aerial_print_env.sim.tick`): :func:`~aerial_print_env.sim.tick.control_tick` (the
reference gather with the residuals, the SE(3) law of
:func:`aerial_print_env.flight.kernel.lee_fleet` with the controller's own parameters and
integral state, the rotor commands, the body drag when the shared air is off, and the pinning),
:func:`~aerial_print_env.sim.aero.aero_tick` (the shared air's loads at this tick's rotor
commands) and :func:`~aerial_print_env.sim.fleet_state.read_fleet` (the state read-out); the failure checks, the
observation block and the per-step masks are compiled too. ``SE3Controller.compute`` runs the
same law; ``tests/sim/test_tick.py`` checks the two paths agree.

Wrecks: a failed UAV takes no further part (its chunks are abandoned). Its rotors stop (zero
thrust; lagged motors spin down with their time constant) and it falls under gravity, with the air
drag of the scenario, checked at every policy step (:func:`~aerial_print_env.sim.failures.wreck_rest`).
When it comes down on the ground it is laid turned over on its rotor discs where it landed
(:func:`~aerial_print_env.sim.failures.lying_pose`); when it comes down on the part (a sphere's
lowest point in a voxel of the laid beads) it stays as it touched. Either way it is then held there
(pinned, asleep). Collisions are checked against every UAV: a flying UAV that touches a wreck,
falling or lying, or a docked UAV on its pad fails with HIT_UAV, and ``failure_other`` names whom it
hit. A non-finite state ends the episode (``nan_reason``); a UAV with a non-finite pose stays
where it last was finite.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import NamedTuple

import mujoco
import numpy as np
import trimesh

from ..config import Config, ConfigError
from ..config.scenario import FailureConfig
from ..flight.controller import SE3Controller
from ..flight.kernel import OUT_WIDTH
from ..flight.params import VehicleParams
from ..flight.state import FleetState
from ..planning.taskgraph import TaskGraph
from .aero import POINTS, aero_scalars, aero_tick, arm_bodies
from .deposition import Deposition, chunk_colors
from ..slicing.toolpath import Toolpath
from .axis_score import score_axis
from .disturbances import M_ARM, M_ARM_RATE, M_NOZZLE, M_OMEGA, M_POS, M_ROT, M_VEL, SensorNoise, Wind
from ..flight.kinematics import arm_vector
from .failures import Failure, PartGrid, UAVShape, detect_failures, lying_pose, wreck_rest
from .fleet_state import S_ARM, S_ARM_RATE, S_NOZZLE, S_OMEGA, S_POS, S_QUAT, S_ROT, S_VEL, STATE_WIDTH, read_fleet
from .tick import (ACT_ARM, ACT_BODY, ACT_ROTOR, ACT_WIDTH, MASKS, RES_ACC, RES_POS, RES_WIDTH, SC_ARM_MASS, SC_DT,
                   SC_K_DRAG, SC_L_EX, SC_L_G, SC_TILT, SC_WIDTH, all_finite, control_tick, gather_columns_ahead,
                   gather_rows, step_masks)
from .tick import MASK_ALIVE, MASK_HELD, MASK_PINNED, MASK_PRINTING
from .mission import ChunkState, Mission, Phase
from .force_sensor import (ForceSensorError, StepForce, fed_forward, reading_key, step_acceleration, tick_reading,
                           vehicle_masses)
from .mjcf import FleetIndex, TankMass, fleet_mjcf
from .payload import PayloadFollower
from .references import (ARM_ANGLE, ARM_SERVO, BODY, BODY_ACC, BODY_VEL, EXTRUDING, NOZZLE, OMEGA_D, PATH_S,
                         REF_YAW, TOOL_AXIS, Track, TrackPool, flat_from_rows, nozzle_from_rows, segment_from_rows)
from .support import SupportMap

_DOCKED, _FINISHED, _PRINT = int(Phase.DOCKED), int(Phase.FINISHED), int(Phase.PRINT)
_NO_FAILURE = int(Failure.NONE)  # (an enum member's lookup costs more than the comparison)

FAILURE_CHECK_S = 0.1  # collisions, flips and leaving the site are checked at 10 Hz (NaN at every step)
_BAD_WARNING_IDS = tuple(int(w) for w in (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                                            mujoco.mjtWarning.mjWARN_BADQACC))
_NONE_FAILED = np.zeros(0, dtype=np.int64)
_NO_PIN = (_NONE_FAILED, np.zeros(0), _NONE_FAILED, _NONE_FAILED, _NONE_FAILED)


def rates(config: Config) -> tuple[float, int, int]:
    """Controller period and the integer ratios physics/controller and controller/policy."""
    fl, env = config.flight, config.env
    phys, ctrl, pol = fl.physics_rate_hz, fl.controller_rate_hz, env.policy_rate_hz
    nstep, ticks = phys / ctrl, ctrl / pol
    if abs(nstep - round(nstep)) > 1e-9 or round(nstep) < 1:
        raise ConfigError(f"config key 'flight.physics_rate_hz' ({phys:g}) must be an integer multiple of"
                          f" 'flight.controller_rate_hz' ({ctrl:g})")
    if abs(ticks - round(ticks)) > 1e-9 or round(ticks) < 1:
        raise ConfigError(f"config key 'flight.controller_rate_hz' ({ctrl:g}) must be an integer multiple of"
                          f" 'env.policy_rate_hz' ({pol:g})")
    return 1.0 / ctrl, int(round(nstep)), int(round(ticks))


def _mesh_xml(meshes: dict[int, trimesh.Trimesh]) -> tuple[str, str]:
    """Assets and faint, non-colliding geoms for the chunk meshes."""
    assets, geoms = [], []
    for cid, mesh in meshes.items():
        v = " ".join(f"{x:.6g}" for x in np.asarray(mesh.vertices).ravel())
        f = " ".join(str(int(i)) for i in np.asarray(mesh.faces).ravel())
        assets.append(f'<mesh name="chunk_{cid}" vertex="{v}" face="{f}"/>')
        rgb = chunk_colors(np.array([cid]))[0] / 255.0
        geoms.append(f'<geom name="chunk_{cid}" type="mesh" mesh="chunk_{cid}" contype="0" conaffinity="0"'
                     f' group="2" rgba="{rgb[0]:.3f} {rgb[1]:.3f} {rgb[2]:.3f} 0.12"/>')
    return "\n".join(assets), "\n".join(geoms)


class Measured(NamedTuple):
    """The state as the sensors report it (noisy when the scenario says so); a named tuple, made
    twice per policy step (cheaper to build than a frozen dataclass)."""

    position: np.ndarray
    velocity: np.ndarray
    rotation: np.ndarray
    angular_velocity: np.ndarray
    arm_angle: np.ndarray
    arm_rate: np.ndarray
    nozzle: np.ndarray


def ideal_beads(toolpath: Toolpath, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Beads exactly on a toolpath's extrusion segments, every ``spacing`` m: centres (M, 3), volumes (M,)."""
    ext = toolpath.select(toolpath.extruding)
    if len(ext) == 0:
        return np.zeros((0, 3)), np.zeros(0)
    length = ext.length
    count = np.maximum(np.round(length / spacing).astype(np.int64), 1)
    seg = np.repeat(np.arange(len(ext)), count)
    local = np.arange(len(seg)) - np.repeat(np.cumsum(count) - count, count)
    t = (local + 0.5) / count[seg]
    centre = ext.start[seg] + t[:, None] * (ext.end[seg] - ext.start[seg])
    return centre, ext.volume[seg] / count[seg]


class FleetSim:
    """A fleet printing a task graph in one MuJoCo world (see the module docstring)."""

    def __init__(self, config: Config, graph: TaskGraph, tracks: Mapping[int, Track],
                 meshes: dict[int, trimesh.Trimesh] | None = None) -> None:
        sc = config.scenario
        fleet = config.fleet
        arm = replace(fleet.arm, mode=sc.effective_arm_mode(fleet.arm.mode))
        uav = replace(fleet.uav, motor_time_constant=sc.effective_motor_time_constant(fleet.uav.motor_time_constant))
        fleet = replace(fleet, arm=arm, uav=uav)
        self.config = replace(config, fleet=fleet)
        self.graph = graph
        self.n = graph.n_uavs
        if self.n != fleet.count:
            raise ConfigError(f"the task graph has {self.n} UAVs but config key 'fleet.count' is {fleet.count}")
        missing = sorted({t.id for t in graph.tasks} - set(tracks))
        if missing:
            raise ValueError(f"no print track for chunks {missing}")
        self.dt, self.nstep, self.ticks_per_step = rates(self.config)
        self.step_dt = self.dt * self.ticks_per_step
        self.chunk_ids = [t.id for t in graph.tasks]
        assets, geoms = _mesh_xml(meshes or {})
        xml = fleet_mjcf(fleet, n_uavs=self.n, pads=np.asarray(graph.pads),
                         physics_rate_hz=config.flight.physics_rate_hz,
                         arm_mode=arm.mode, extra_assets=assets, extra_geoms=geoms, contacts=False)
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.model.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        self.data = mujoco.MjData(self.model)
        self.index = FleetIndex.from_model(self.model, self.n)
        self._tree = self.model.body_treeid[self.index.body].astype(np.int64)
        self._sleep_key = b""
        self.tank = TankMass(self.model, self.index, fleet)
        self.capacity = np.array(fleet.capacities_m3 * self.n)[: self.n] if len(fleet.capacities_m3) == 1 \
            else np.array(fleet.capacities_m3)
        self.tracks = tracks  # a mapping; a TrackStore builds or loads a chunk's track only when it flies
        self.pool = TrackPool()  # the tracks in flight (sim.mission fetches and releases them)
        self.mission = Mission(self.config, graph, self.pool, tracks, self.dt)
        self.shape = UAVShape(fleet)
        lo = np.min([t.extent_lo for t in graph.tasks], axis=0)
        hi = np.max([t.extent_hi for t in graph.tasks], axis=0)
        if meshes:
            lo = np.minimum(lo, np.min([m.bounds[0] for m in meshes.values()], axis=0))
            hi = np.maximum(hi, np.max([m.bounds[1] for m in meshes.values()], axis=0))
        self.bead_width = config.slicer.bead_width
        self.grid = PartGrid(lo, hi, self.bead_width)
        self.deposition = Deposition(self.n, config.env.bead_spacing * self.bead_width)
        sup = config.scenario.support
        self.support = SupportMap(lo, hi, self.bead_width, config.slicer.layer_height, sup.tolerance,
                                  sup.min_fraction)
        self._has_arm = self.index.arm_qpos >= 0
        self._tilt = fleet.arm.tilt
        self._actuators = np.empty((self.n, ACT_WIDTH), dtype=np.int64)  # the tick's actuator block
        self._actuators[:, ACT_BODY] = self.index.body
        self._actuators[:, ACT_ROTOR:ACT_ROTOR + 4] = self.index.ctrl
        # an actuated arm's servo follows the tracks' ARM_SERVO column (they follow the tool axis)
        self._follow = arm.mode == "actuated"
        self._actuators[:, ACT_ARM] = self.index.arm_ctrl if self._follow else -1
        self._arm_scalars = (arm.mass, arm.length_to_joint, arm.length_to_nozzle)
        self.axis_sq = np.zeros(self.n)  # tool-axis error of each UAV's extruding samples: sum of squares, deg^2
        self.axis_count = np.zeros(self.n, dtype=np.int64)
        self.axis_max = np.zeros(self.n)  # deg
        self._zero_residual = np.zeros((self.n, RES_WIDTH))
        self._k_drag = 0.5 * config.scenario.wind.air_density * config.scenario.wind.drag_area
        # the shared air (sim.aero): downwash, rotor drag, arm load; it takes over the body drag
        self._aero = config.scenario.aero.enabled
        self._aero_scalars = aero_scalars(self.config)
        self._arm_body = arm_bodies(self.model, self.n)
        self.airspeed = np.zeros((self.n, POINTS, 3))  # the last tick's airspeed at each UAV's points (sim.aero)
        self._qadr = np.ascontiguousarray(self.index.qpos[:, 0], dtype=np.int64)
        self._vadr = np.ascontiguousarray(self.index.qvel[:, 0], dtype=np.int64)
        self._arm_q = np.ascontiguousarray(self.index.arm_qpos, dtype=np.int64)
        self._arm_v = np.ascontiguousarray(self.index.arm_qvel, dtype=np.int64)
        self.failure_every = max(1, int(round(FAILURE_CHECK_S / self.step_dt)))
        self.failure_config = site_for_pads(config, np.asarray(graph.pads, float), float(self.mission.cruise_z.max()))
        self._dock_qpos = np.zeros((self.n, 7))
        self._dock_qpos[:, 0:3] = self.mission.docks  # a free joint's qpos: position, then quaternion
        self._dock_qpos[:, 3] = 1.0
        self._key = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, "hover")
        # views of MuJoCo's arrays the tick reads and writes (they live as long as ``data``), and
        # the state read-out's constants
        d = self.data
        self._mj = (d.ctrl, d.xfrc_applied, d.qpos, d.qvel)
        self._read_constants = (float(self._tilt), float(arm.length_to_joint), float(arm.length_to_nozzle))
        self._warnings = tuple(self.data.warning[i] for i in _BAD_WARNING_IDS)
        self.renderer = None
        self._episode = 0  # counts resets: a reset may rewrite the pool's legs
        # the vehicle parameters with full tanks, every reset's (a frozen dataclass; the controller
        # packs copies of its arrays and replaces it as the tanks empty)
        self._params_full = VehicleParams.from_fleet(self.config.fleet, material_m3=self.capacity, n=self.n)
        self._rows_key: tuple | None = None
        self.reset(0)

    # -- episode ---------------------------------------------------------------------------
    def _start_motors_at_ctrl(self) -> None:
        """Start lagged motors at their commanded thrust: a keyframe sets ctrl but not the filter state."""
        for a in range(self.model.nu):
            adr = self.model.actuator_actadr[a]
            if adr >= 0:
                self.data.act[adr] = self.data.ctrl[a]

    def reset(self, seed: int | None = None, print_start: dict[int, tuple[int, int]] | None = None,
              prelaid: dict[int, Toolpath] | None = None) -> None:
        """Back to the start: every UAV docked on its pad with full tanks, no beads.

        ``print_start`` {uav: (chunk, row)} starts those UAVs mid-print instead, on their
        reference state at that row of the chunk's track; ``prelaid`` {chunk: toolpath} lays the
        beads of those (partial) toolpaths as printed before the episode (uav index -1).
        """
        self.rng = np.random.default_rng(seed)
        self._episode += 1
        sc = self.config.scenario
        self._pin_cache, self._pin_version = None, 0
        self._allow_sleep(np.zeros(self.n, bool))
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._key)
        self._start_motors_at_ctrl()
        self.material = self.capacity.copy()
        self.tank.set(self.material)
        params = self._params_full
        self.controller = SE3Controller(params,
                                        self.config.flight, on_invalid="flag", dt=self.dt)
        self.payload = PayloadFollower(self.tank, self.config.fleet, self.controller)
        self.wind = Wind(sc.wind, self.n, self.rng)
        self.noise = SensorNoise(sc.noise, self.n, self.rng)
        # the force sensor's error, from a stream of its own: no other draw of the episode moves
        self.force_error = ForceSensorError(sc.noise, self.n,
                                            np.random.default_rng(self.rng.bit_generator.seed_seq.spawn(1)[0]))
        calm = not self.wind.enabled_gusts and not np.any(self.wind.mean)
        self._drag = not calm or sc.wind.drag_area > 0
        self.mission.reset()
        self.deposition.reset()
        self.support.reset()
        self.grid.reset()
        self.tick = 0
        self.time = 0.0
        self.failure = np.zeros(self.n, dtype=np.int64)
        self.failure_time = np.full(self.n, np.nan)
        self.failure_chunk = np.full(self.n, -1, dtype=np.int64)
        self.failure_other = np.full(self.n, -1, dtype=np.int64)  # whom a HIT_UAV UAV hit (-1: none)
        self.falling = np.zeros(self.n, dtype=bool)  # wrecks not yet come to rest
        self.nan_reason = ""
        self.step_force = StepForce(self.n)  # the force sensor's sum over a policy step's ticks
        self.tick_force = np.zeros((self.n, 3))  # the force sensor's reading of the last tick (step(feed_forward))
        self.extruded = np.zeros(self.n)
        # fresh arrays, not zeroed in place: a batched world's lane views them as rows of its own,
        # and a simulator another lane flew before must not clear that lane's row
        self.axis_sq, self.axis_count, self.axis_max = np.zeros(self.n), np.zeros(self.n, np.int64), np.zeros(self.n)
        self._bad = self._bad_count()
        self._steps = 0
        for u, (cid, row) in (print_start or {}).items():
            self.mission.start_printing(u, cid, row)
            self._place_on_reference(u, self.pool.data[self.mission.print_offset[cid] + row])
        for cid, tp in (prelaid or {}).items():
            centre, vol = ideal_beads(tp, self.deposition.spacing)
            new = self.deposition.lay(centre, vol, -1.0, cid, -1)
            self.grid.add(self.deposition.centre[new])
            self.support.fill(centre)  # the part printed before holds
            done = float(vol.sum())
            for u in {self.mission.slots[cid].uav} if cid in self.mission.slots else set():
                self.material[u] = max(self.material[u] - done, 0.0)
        if print_start or prelaid:
            self.tank.set(self.material)
            self.controller.set_params(VehicleParams.from_fleet(self.config.fleet, material_m3=self.material, n=self.n))
        mujoco.mj_forward(self.model, self.data)
        self.pinned_qpos = self.data.qpos[self.index.qpos].copy()
        self._read_state()
        self.measured = self._measure()
        self.last_rows = self._gather(0)
        if print_start:
            self._start_motors_on_command(np.array(sorted(print_start)))

    def _start_motors_on_command(self, uavs: np.ndarray) -> None:
        """UAVs started mid-print get their first controller command as the (lagged) motors' state,
        so they begin in trim rather than at the keyframe's pad-hover thrust (a spurious transient)."""
        meas = self.measured
        state = FleetState(meas.position, meas.velocity, meas.rotation, meas.angular_velocity)
        thrust, _ = self.controller.compute(state, flat_from_rows(self.last_rows, None, None))
        self.controller.reset()
        ids = self.index.ctrl[uavs]
        self.data.ctrl[ids] = thrust[uavs]
        adr = self.model.actuator_actadr[ids]
        has = adr >= 0
        self.data.act[adr[has]] = thrust[uavs][has]

    def _place_on_reference(self, u: int, row: np.ndarray) -> None:
        """Put UAV ``u`` on a reference row: position, velocity, flat attitude, body rates."""
        from ..flight.kinematics import flat_attitude

        rot = flat_attitude(row[BODY_ACC][None], np.array([row[REF_YAW]]))[0]
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, rot.ravel())
        d, idx = self.data, self.index
        d.qpos[idx.qpos[u]] = np.r_[row[BODY], quat]
        d.qvel[idx.qvel[u]] = np.r_[row[BODY_VEL], row[OMEGA_D]]
        if self._has_arm[u]:
            d.qpos[idx.arm_qpos[u]] = float(row[ARM_ANGLE]) if self._follow else self.config.fleet.arm.tilt
            d.qvel[idx.arm_qvel[u]] = 0.0
            if self._follow and idx.arm_ctrl[u] >= 0:
                d.ctrl[idx.arm_ctrl[u]] = float(row[ARM_SERVO])

    # -- state -----------------------------------------------------------------------------
    def _read_state(self) -> None:
        """The fleet's true state from ``qpos``/``qvel`` (one compiled call; fresh arrays each time)."""
        tilt, l_ex, l_g = self._read_constants
        _, _, qpos, qvel = self._mj
        st = np.empty((self.n, STATE_WIDTH))
        read_fleet(qpos, qvel, self._qadr, self._vadr, self._arm_q, self._arm_v, tilt, l_ex, l_g, st)
        self.pos, self.vel, self.omega, self.quat = st[:, S_POS], st[:, S_VEL], st[:, S_OMEGA], st[:, S_QUAT]
        self.rot = st[:, S_ROT].reshape(self.n, 3, 3)
        self.arm_angle, self.arm_rate, self.nozzle = st[:, S_ARM], st[:, S_ARM_RATE], st[:, S_NOZZLE]

    def _measure(self) -> Measured:
        if not self.noise.enabled:
            return Measured(self.pos, self.vel, self.rot, self.omega, self.arm_angle, self.arm_rate, self.nozzle)
        arm = self.config.fleet.arm
        m = self.noise.measure(self.pos, self.vel, self.rot, self.omega, self.arm_angle, self.arm_rate,
                               arm.length_to_joint, arm.length_to_nozzle)
        return Measured(m[:, M_POS], m[:, M_VEL], m[:, M_ROT].reshape(self.n, 3, 3), m[:, M_OMEGA], m[:, M_ARM],
                        m[:, M_ARM_RATE], m[:, M_NOZZLE])

    @property
    def alive(self) -> np.ndarray:
        """UAVs still taking part (not failed)."""
        return self.failure == _NO_FAILURE

    # -- stepping --------------------------------------------------------------------------
    def step(self, residual_acc: np.ndarray | None = None, residual_pos: np.ndarray | None = None,
             feed_forward: float = 0.0) -> dict:
        """Advance one policy step; returns what happened (new bead indices, failures, events).

        ``feed_forward`` > 0 (m/s^2) feeds the force sensor's reading of each tick forward at the next
        tick (:func:`~aerial_print_env.sim.force_sensor.tick_reading`, one tick late, as an
        accelerometer read by the controller would give it): the tick's acceleration residual is
        ``clip(residual_acc + clip(-reading, -ff, ff), -ff, ff)`` per axis (0: the residual as given)."""
        if self.nan_reason:
            raise RuntimeError(f"the episode has ended ({self.nan_reason}); call reset()")
        k_ticks, n = self.ticks_per_step, self.n
        d, m, mission = self.data, self.model, self.mission
        nozzles = np.empty((k_ticks + 1, n, 3))
        nozzles[0] = self.nozzle
        vol = np.zeros((k_ticks, n))
        chunk = np.empty((k_ticks, n), dtype=np.int64)
        chunk[:] = mission.chunk
        ref_s = np.empty((k_ticks, n))
        t0 = self.time
        masks = np.empty((MASKS, n), dtype=bool)
        flags = step_masks(mission.phase, self.failure, _DOCKED, _FINISHED, _PRINT, masks)
        pinned, printing = masks[MASK_PINNED], masks[MASK_PRINTING]
        any_pinned, any_printing = bool(flags & 1), bool(flags & 2)
        if self.falling.any():  # a falling wreck is not held: unpowered, it falls
            pinned &= ~self.falling
            any_pinned = bool(pinned.any())
        self._allow_sleep(pinned)
        if any_pinned:  # a sleeping UAV stays put by itself; writing its qpos would wake it
            alive, held = masks[MASK_ALIVE], masks[MASK_HELD]
            awake = pinned & (d.tree_asleep[self._tree] < 0)
            pin_q, pin_val, pin_v, pin_arm_q, pin_arm_v = self._pin_targets(awake, held & alive & awake)
        else:
            pin_q, pin_val, pin_v, pin_arm_q, pin_arm_v = _NO_PIN
        pins = (pin_q, pin_v, pin_arm_q, pin_arm_v)
        residual = self._zero_residual  # the tick's residual block
        if residual_acc is not None or residual_pos is not None:
            residual = np.zeros((n, RES_WIDTH))
            if residual_acc is not None:
                residual[:, RES_ACC] = residual_acc
            if residual_pos is not None:
                residual[:, RES_POS] = residual_pos
        law = self.controller.kernel_arguments()
        pool = self.pool.data
        mj = self._mj
        scalars = np.empty(SC_WIDTH)
        scalars[SC_TILT], scalars[SC_DT] = float(self._tilt), self.dt
        scalars[SC_K_DRAG] = self._k_drag if self._drag and not self._aero else 0.0
        scalars[SC_ARM_MASS], scalars[SC_L_EX], scalars[SC_L_G] = self._arm_scalars
        gusts = self._drag and self.wind.enabled_gusts
        wind = self.wind.field()
        self.step_force.start()
        fed = feed_forward > 0
        if fed:  # the tick's residual block, on the acceleration residual as given
            base_acc = residual[:, RES_ACC]  # the block as given (the ticks write a copy of it)
            residual = residual.copy()
            mass = vehicle_masses(m, self.index.body)
            err = self.force_error
            white = err.tick_noise(k_ticks, reading_key(self._episode, self.tick + k_ticks))
            on = np.full(n, err.enabled)
        for k in range(k_ticks):
            rows = np.empty((n, pool.shape[1]))
            out = np.empty((n, OUT_WIDTH))
            if gusts:
                self.wind.step(self.dt)
                wind = self.wind.field()
            if fed:
                residual[:, RES_ACC] = fed_forward(base_acc, self.tick_force, feed_forward)
            meas = self.measured
            # reference rows, the law, rotor commands, drag, the pinned UAVs held, the material
            # extruded: one compiled call
            control_tick(pool, mission.track, self.tick, residual,
                         (meas.position, meas.velocity, meas.rotation, meas.angular_velocity), law, out, rows,
                         masks, self._actuators, mj, pins, pin_val, wind, self.vel, self.material, vol, scalars, k)
            if self._aero:  # the loads of the shared air at this tick's rotor commands
                aero_tick(self.pos, self.vel, self.rot, self.omega, self.arm_angle, self.arm_rate, wind, d.ctrl,
                          self._actuators, pinned, self._arm_body, d.xfrc_applied, self._aero_scalars, self.airspeed)
            self.last_rows = rows
            ref_s[k] = rows[:, PATH_S]
            mujoco.mj_step(m, d, self.nstep)
            self.step_force.add(d, self.index.body, self._arm_body)
            self.tick += 1
            self.time = self.tick * self.dt
            self._read_state()
            if fed:
                self.tick_force = tick_reading(self.step_force.last, mass, self.rot, err.bias, on, white[k])
            nozzles[k + 1] = self.nozzle
            self.measured = self._measure()
        if any_printing:
            self._score_axis(printing)
        return self._after_step(nozzles, vol, chunk, t0, any_printing, ref_s)

    def _score_axis(self, printing: np.ndarray) -> None:
        """Tool-axis error (flown: attitude and true joint angle; planned: the row's TOOL_AXIS) of
        the UAVs extruding now, sampled once per policy step into the per-UAV sums (one compiled
        call, :func:`~aerial_print_env.sim.axis_score.score_axis`)."""
        score_axis(printing, self.last_rows, self.rot, self.arm_angle, EXTRUDING, TOOL_AXIS.start, self.axis_sq,
                   self.axis_count, self.axis_max)

    def _allow_sleep(self, pinned: np.ndarray) -> None:
        """Let MuJoCo put the pinned UAVs (docked or failed, held still every tick) to sleep, so
        their dynamics cost nothing; the others may never sleep (a policy change wakes them)."""
        key = pinned.tobytes()
        if key == self._sleep_key:
            return
        self._sleep_key = key
        policy = np.where(pinned, int(mujoco.mjtSleepPolicy.mjSLEEP_ALLOWED),
                          int(mujoco.mjtSleepPolicy.mjSLEEP_NEVER))
        self.model.tree_sleep_policy[self._tree] = policy

    def _bad_count(self) -> int:
        a, b, c = self._warnings  # live views of MuJoCo's warning counters
        return a.number + b.number + c.number

    def _pin_targets(self, pinned: np.ndarray, docked: np.ndarray) -> tuple[np.ndarray, ...]:
        """Where the pinned UAVs are held this step: ``docked`` ones on their dock, failed ones
        where they failed, the arm at its tilt (qpos and qvel addresses, qpos values, arm
        addresses); cached until the pinned set, the docked set or a failure pose changes."""
        key = (pinned.tobytes(), docked.tobytes(), self._pin_version)
        if self._pin_cache is not None and self._pin_cache[0] == key:
            return self._pin_cache[1]
        idx = self.index
        q = np.where(docked[:, None], self._dock_qpos, self.pinned_qpos)
        arm = pinned & self._has_arm
        i64 = np.int64
        targets = (idx.qpos[pinned].ravel().astype(i64), np.ascontiguousarray(q[pinned].ravel()),
                   idx.qvel[pinned].ravel().astype(i64), idx.arm_qpos[arm].astype(i64), idx.arm_qvel[arm].astype(i64))
        self._pin_cache = (key, targets)
        return targets

    def _after_step(self, nozzles: np.ndarray, vol: np.ndarray, chunk: np.ndarray, t0: float,
                    any_printing: bool = True, ref_s: np.ndarray | None = None) -> dict:
        dep = self.deposition
        start = dep.count
        new = dep.deposit(nozzles, vol, chunk, t0, self.dt, ref_s) if any_printing or not dep.idle else _NONE_FAILED
        self._settle(start)  # the beads just laid: start to dep.count
        used = vol.sum(axis=0) if any_printing else None  # nobody printing: no material moved
        if used is not None:
            self.material = np.maximum(self.material - used, 0.0)
            self.extruded += used
        if used is not None and self.config.scenario.payload_mass_falls and used.any():
            self.payload.update(self.material, self.time)
        return self._after_deposit(new)

    def _after_deposit(self, new: np.ndarray) -> dict:
        """The rest of a step once its beads ``new`` are laid and the tanks follow: failures, wrecks,
        the mission's next phases; the step's report (the batched world calls it for lanes that need it)."""
        # failures of the UAVs in flight; MuJoCo resets the data itself when qpos, qvel or qacc go
        # bad, so its warning counters tell too
        bad = self._bad_count()
        finite = bad == self._bad and all_finite(self.data.qpos, self.data.qvel)
        self._bad = bad
        self._steps += 1
        if self.falling.any():
            self._land_wrecks()
        if self._steps % self.failure_every == 0 or not finite:
            code, hit = self._failure_codes(self.pos, self.rot, self.nozzle, self.last_rows)
            failed_now = np.flatnonzero(code != Failure.NONE)
        else:
            code, failed_now = None, _NONE_FAILED
        abandoned: list[int] = []
        for u in failed_now:
            self.failure[u] = code[u]
            self.failure_time[u] = self.time
            self.failure_chunk[u] = self.mission.chunk[u]
            self.failure_other[u] = hit[u]
            abandoned += self.mission.fail(int(u))
            start = self.deposition.count
            flushed = self.deposition.finish([int(u)])  # only the failed UAV's pending material
            self._settle(start)
            new = np.concatenate([new, flushed])
            q = self.data.qpos[self.index.qpos[u]]
            if code[u] != Failure.NAN_STATE and np.all(np.isfinite(q)):
                self.falling[u] = True  # a wreck: it falls until it comes to rest
            else:
                self.pinned_qpos[u] = np.where(np.isfinite(q), q, self.pinned_qpos[u])
            self._pin_version += 1
        nan_uavs = np.flatnonzero(code == Failure.NAN_STATE) if code is not None else _NONE_FAILED
        if not finite or len(nan_uavs):
            self.nan_reason = f"non-finite MuJoCo state at t = {self.time:.3f} s" + (
                f" (UAV {', '.join(map(str, nan_uavs))})" if len(nan_uavs) else "")
        events = self.mission.update(self.tick, self.time) if not self.nan_reason else []
        return {"beads": new, "failed": failed_now, "abandoned": abandoned, "events": events}

    def _failure_codes(self, pos: np.ndarray, rot: np.ndarray, nozzle: np.ndarray, rows: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray]:
        """The failure check of the UAVs in flight at this true state and these reference rows: a
        code per UAV (N,) and whom a HIT_UAV one hit (N,) (the batched world screens its lanes with it)."""
        fc = self.failure_config
        active = self.mission.flying & self.alive
        hit = np.empty(self.n, dtype=np.int64)
        code = detect_failures(self.shape, fc, pos, rot, nozzle, active, self.grid, nozzle_from_rows(rows),
                               fc.ground_penetration, fc.ground_drop, obstacle=~active, hit=hit)
        return code, hit

    def _land_wrecks(self) -> None:
        """Falling wrecks that came down on the ground are laid on it (turned over, where they
        landed), those that came down on the part stay as they touched it; both are then held."""
        fall = np.flatnonzero(self.falling)
        ground, part = wreck_rest(self.shape, self.pos[fall], self.rot[fall], self.nozzle[fall], self.grid)
        if not (ground.any() or part.any()):
            return
        arm = self.config.fleet.arm
        r_arm = arm_vector(self._tilt, arm.length_to_joint, arm.length_to_nozzle)
        for k, u in enumerate(fall):
            if part[k]:
                self.pinned_qpos[u] = self.data.qpos[self.index.qpos[u]]
            elif ground[k]:
                self.pinned_qpos[u] = lying_pose(self.shape, self.pos[u], self.rot[u], r_arm)
            else:
                continue
            self.falling[u] = False
            self._pin_version += 1

    def _settle(self, start: int) -> None:
        """The beads laid from index ``start`` on (every deposition method lays a run of them) join
        the part grid (collisions) and settle onto what supports them, on views of the deposition's
        arrays: their fall and unsupported flag written in place."""
        dep = self.deposition
        if dep.count <= start:
            return
        centre, volume, uav, drop, unsupported = dep.rows(start)
        self.grid.add(centre)
        axis = None
        if self._follow:  # layers along the planned tool axis: the layer below lies back along it
            axis = np.zeros((len(centre), 3))
            axis[:, 2] = 1.0
            own = uav >= 0
            axis[own] = self.last_rows[uav[own]][:, TOOL_AXIS]
            axis /= np.linalg.norm(axis, axis=1, keepdims=True)
        self.support.settle(centre, volume, axis=axis, out=(drop, unsupported))

    def finish(self) -> np.ndarray:
        """Lay every UAV's pending material and settle it (the end of an episode); the new beads."""
        start = self.deposition.count
        new = self.deposition.finish()
        self._settle(start)
        return new

    # -- views -----------------------------------------------------------------------------
    def _gather(self, tick: int) -> np.ndarray:
        """Every UAV's pool row at ``tick`` as float64 (N, width), one compiled gather."""
        ms = self.mission
        rows = np.empty((self.n, self.pool.data.shape[1]))
        gather_rows(self.pool.data, ms.track, int(tick), rows)
        return rows

    def reference_nozzle(self, ahead: np.ndarray | None = None) -> np.ndarray:
        """Reference nozzle positions: now (N, 3), or ``ahead`` ticks ahead (N, L, 3)."""
        if ahead is None:
            return nozzle_from_rows(self._gather(self.tick))
        ms = self.mission
        ahead = np.ascontiguousarray(ahead, dtype=np.int64).reshape(-1)
        out = np.empty((self.n, len(ahead), 3))
        gather_columns_ahead(self.pool.data, ms.track, int(self.tick), ahead, NOZZLE.start, out)
        return out

    def external_acceleration(self) -> np.ndarray:
        """The mean external force of the last policy step on each UAV over its mass (N, 3), m/s^2, world
        frame (:mod:`aerial_print_env.sim.force_sensor`: an accelerometer's, with the scenario's sensor
        error); 0 before the episode's first step."""
        exact = step_acceleration(self.model, self.index.body, self.step_force)
        rot = self.data.xmat[self.index.body].reshape(-1, 3, 3)
        return self.force_error.read(exact, rot, self.step_force.ticks, reading_key(self._episode, self.tick))

    def reference_rows(self) -> np.ndarray:
        """Every UAV's reference row now (N, width), gathered once per tick and track state (the reward
        and the observation both ask for it after a step): the same array until then, not to be written."""
        key = (self._episode, self.tick, self.mission.track.tobytes(), id(self.pool.data))
        if self._rows_key != key:  # in an episode the pool only grows: rows once written stay
            self._rows = self._gather(self.tick)
            self._rows_key = key
        return self._rows

    def segment(self) -> np.ndarray:
        return segment_from_rows(self.reference_rows())

    @property
    def done(self) -> bool:
        return self.mission.all_done or bool(self.nan_reason)

    def chunk_states(self) -> dict[int, str]:
        return {cid: log.state.name.lower() for cid, log in self.mission.log.items()}

    # -- rendering -------------------------------------------------------------------------
    def render(self, width: int = 640, height: int = 480, camera: dict | None = None,
               max_beads: int = 9000) -> np.ndarray:
        """An RGB image (H, W, 3) uint8 of the fleet, the beads coloured by chunk, the chunks faint."""
        from .render import render_frame

        return render_frame(self, width, height, camera, max_beads)

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None


__all__ = ["ChunkState", "FleetSim", "Measured", "Phase", "ideal_beads", "rates"]


def site_for_pads(config: Config, pads: np.ndarray, cruise_top: float = 0.0) -> "FailureConfig":
    """The scenario's failure limits with the site widened to hold the pads and the mission's cruise
    altitudes: a UAV on its pad, climbing from it or cruising at its own altitude never leaves the
    site (its radius is at least the pads' farthest distance plus two UAV spans and 1 m, its ceiling
    at least the highest cruise altitude ``cruise_top`` plus two UAV spans and 1 m; a large fleet's
    staggered altitudes rise above the default 8 m ceiling)."""
    fc = config.scenario.failure
    far = float(np.max(np.linalg.norm(pads[:, :2], axis=1), initial=0.0)) if len(pads) else 0.0
    margin = 2.0 * config.fleet.uav.size + 1.0
    if fc.site_radius < far + margin:
        fc = replace(fc, site_radius=far + margin)
    if fc.ceiling < cruise_top + margin:
        fc = replace(fc, ceiling=cruise_top + margin)
    return fc
