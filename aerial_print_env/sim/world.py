"""The fleet simulator: one MuJoCo world, the SE(3) controller in the loop, a task graph as the episode.

``FleetSim(config, graph, tracks, meshes)`` builds one model with every UAV
(:func:`aerial_print_env.sim.mjcf.fleet_mjcf`, with the scenario's arm mode and motor lag, the
chunk meshes drawn faintly) and runs it in three nested rates: physics at
``flight.physics_rate_hz`` (``mj_step`` with ``nstep``, no Python per physics step), the
controller at ``flight.controller_rate_hz`` (one vectorised call for the fleet), and the caller's
step at ``env.policy_rate_hz``. Per controller tick: read the state of all UAVs from
``qpos``/``qvel``, add the sensor noise, look up every UAV's reference in the track pool (one
gather), add the residual, compute the rotor thrusts, apply the wind drag as an external force,
pin the docked and the failed UAVs, and step the physics. Per step: lay the beads of the nozzle
path (:class:`~aerial_print_env.sim.deposition.Deposition`), empty the tanks, detect failures
(collision spheres, flips, leaving the site: at 10 Hz; a non-finite state: every step), and let
the :class:`~aerial_print_env.sim.mission.Mission` move UAVs to their next phase. Physical
contact with the ground stays on in MuJoCo; failures themselves are detected geometrically.

A failed UAV is frozen where it failed and takes no further part (its chunks are abandoned); a
non-finite state ends the episode (``nan_reason``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import mujoco
import numpy as np
import trimesh

from ..config import Config, ConfigError
from ..flight.controller import SE3Controller
from ..flight.params import GRAVITY, VehicleParams
from ..flight.state import FleetState
from ..planning.taskgraph import TaskGraph
from .deposition import Deposition, chunk_colors
from .disturbances import SensorNoise, Wind
from .failures import Failure, PartGrid, UAVShape, detect_failures
from .mission import ChunkState, Mission, Phase
from .mjcf import FleetIndex, TankMass, fleet_mjcf
from ..slicing.toolpath import Toolpath
from .references import FLOW, REF_YAW, Track, TrackPool, flat_from_rows, nozzle_from_rows, segment_from_rows

MASS_UPDATE_S = 0.5  # the controller's mass model follows the tanks at this period
FAILURE_CHECK_S = 0.1  # collisions, flips and leaving the site are checked at 10 Hz (NaN at every step)
_BAD_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)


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


@dataclass(frozen=True, eq=False)
class Measured:
    """The state as the sensors report it (noisy when the scenario says so)."""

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

    def __init__(self, config: Config, graph: TaskGraph, tracks: dict[int, Track],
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
        xml = fleet_mjcf(fleet, n_uavs=self.n, pads=np.asarray(graph.pads), physics_rate_hz=config.flight.physics_rate_hz,
                         arm_mode=arm.mode, extra_assets=assets, extra_geoms=geoms)
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        self.index = FleetIndex.from_model(self.model, self.n)
        self.tank = TankMass(self.model, self.index, fleet)
        self.capacity = np.array(fleet.capacities_m3 * self.n)[: self.n] if len(fleet.capacities_m3) == 1 \
            else np.array(fleet.capacities_m3)
        self.tracks = tracks
        self.pool = TrackPool([tracks[c] for c in self.chunk_ids])
        self.mission = Mission(self.config, graph, self.pool, dict(zip(self.chunk_ids, self.pool.offsets)),
                               tracks, self.dt)
        self.shape = UAVShape(fleet)
        lo = np.min([t.extent_lo for t in graph.tasks], axis=0)
        hi = np.max([t.extent_hi for t in graph.tasks], axis=0)
        if meshes:
            lo = np.minimum(lo, np.min([m.bounds[0] for m in meshes.values()], axis=0))
            hi = np.maximum(hi, np.max([m.bounds[1] for m in meshes.values()], axis=0))
        self.bead_width = config.slicer.bead_width
        self.grid = PartGrid(lo, hi, self.bead_width)
        self.deposition = Deposition(self.n, config.env.bead_spacing * self.bead_width)
        self.hover_thrust = None
        self._has_arm = self.index.arm_qpos >= 0
        self._any_arm = bool(self._has_arm.any())
        self._arm_qpos = np.maximum(self.index.arm_qpos, 0)
        self._arm_qvel = np.maximum(self.index.arm_qvel, 0)
        self._tilt = fleet.arm.tilt
        self._rest_angle = np.full(self.n, fleet.arm.tilt)
        self._rest_rate = np.zeros(self.n)
        self._rest_arm = self._arm_vectors(self._rest_angle)
        self._rot = np.zeros((self.n, 3, 3))
        self._rot9 = self._rot.reshape(self.n, 9)
        self.failure_every = max(1, int(round(FAILURE_CHECK_S / self.step_dt)))
        self._dock_qpos = np.zeros((self.n, 7))
        self._dock_qpos[:, 0:3] = self.mission.docks
        self._dock_qpos[:, 3] = 1.0
        self._key = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, "hover")
        self.renderer = None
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
        sc = self.config.scenario
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._key)
        self._start_motors_at_ctrl()
        self.material = self.capacity.copy()
        self.tank.set(self.material)
        self.controller = SE3Controller(VehicleParams.from_fleet(self.config.fleet, material_m3=self.material, n=self.n),
                                        self.config.flight, on_invalid="flag", dt=self.dt)
        self._next_mass_update = MASS_UPDATE_S
        self.wind = Wind(sc.wind, self.n, self.rng)
        self.noise = SensorNoise(sc.noise, self.n, self.rng)
        self.mission.reset()
        self.deposition.reset()
        self.grid.reset()
        self.tick = 0
        self.time = 0.0
        self.failure = np.zeros(self.n, dtype=np.int64)
        self.failure_time = np.full(self.n, np.nan)
        self.failure_chunk = np.full(self.n, -1, dtype=np.int64)
        self.nan_reason = ""
        self.extruded = np.zeros(self.n)
        self._bad = self._bad_count()
        self._steps = 0
        for u, (cid, row) in (print_start or {}).items():
            self.mission.start_printing(u, cid, row)
            self._place_on_reference(u, self.tracks[cid].rows[row])
        for cid, tp in (prelaid or {}).items():
            centre, vol = ideal_beads(tp, self.deposition.spacing)
            new = self.deposition.lay(centre, vol, -1.0, cid, -1)
            self.grid.add(self.deposition.centre[new])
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
        self.last_rows = self.pool.gather(self.mission.rows(0))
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

        rot = flat_attitude(row[6:9][None], np.array([row[REF_YAW]]))[0]
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, rot.ravel())
        d, idx = self.data, self.index
        d.qpos[idx.qpos[u]] = np.r_[row[0:3], quat]
        d.qvel[idx.qvel[u]] = np.r_[row[3:6], row[15:18]]
        if self._has_arm[u]:
            d.qpos[idx.arm_qpos[u]] = self.config.fleet.arm.tilt
            d.qvel[idx.arm_qvel[u]] = 0.0

    # -- state -----------------------------------------------------------------------------
    def _read_state(self) -> None:
        d, idx = self.data, self.index
        q = d.qpos[idx.qpos]
        v = d.qvel[idx.qvel]
        self.pos = q[:, 0:3]
        self.quat = q[:, 3:7]
        self.vel = v[:, 0:3]
        self.omega = v[:, 3:6]
        if self._any_arm:
            self.arm_angle = np.where(self._has_arm, d.qpos[self._arm_qpos], self._tilt)
            self.arm_rate = np.where(self._has_arm, d.qvel[self._arm_qvel], 0.0)
            r_arm = self._arm_vectors(self.arm_angle)
        else:
            self.arm_angle, self.arm_rate, r_arm = self._rest_angle, self._rest_rate, self._rest_arm
        rot = self._rot
        for i in range(self.n):  # MuJoCo's own conversion: cheaper than numpy for a fleet's handful
            mujoco.mju_quat2Mat(self._rot9[i], self.quat[i])
        self.rot = rot.copy()
        self.nozzle = self.pos + (self.rot @ r_arm[:, :, None])[:, :, 0]

    def _arm_vectors(self, theta: np.ndarray) -> np.ndarray:
        """The nozzle in the body frame for joint angles theta (N,), (N, 3)."""
        arm = self.config.fleet.arm
        out = np.zeros((len(theta), 3))
        out[:, 0] = -arm.length_to_nozzle * np.sin(theta)
        out[:, 2] = -arm.length_to_joint - arm.length_to_nozzle * np.cos(theta)
        return out

    def _measure(self) -> Measured:
        p, v, r, w, a = self.noise.apply(self.pos, self.vel, self.rot, self.omega, self.arm_angle)
        nozzle = p + (r @ self._arm_vectors(a)[:, :, None])[:, :, 0] if self.noise.enabled else self.nozzle
        return Measured(p, v, r, w, a, self.arm_rate, nozzle)

    @property
    def alive(self) -> np.ndarray:
        """UAVs still taking part (not failed)."""
        return self.failure == Failure.NONE

    # -- stepping --------------------------------------------------------------------------
    def step(self, residual_acc: np.ndarray | None = None, residual_pos: np.ndarray | None = None) -> dict:
        """Advance one policy step; returns what happened (new bead indices, failures, events)."""
        if self.nan_reason:
            raise RuntimeError(f"the episode has ended ({self.nan_reason}); call reset()")
        k_ticks, n = self.ticks_per_step, self.n
        d, m, idx, mission = self.data, self.model, self.index, self.mission
        nozzles = np.empty((k_ticks + 1, n, 3))
        nozzles[0] = self.nozzle
        vol = np.zeros((k_ticks, n))
        chunk = np.tile(mission.chunk, (k_ticks, 1))
        t0 = self.time
        alive = self.failure == 0
        pinned = (mission.held | ~alive)
        any_pinned = bool(pinned.any())
        printing = mission.printing & alive
        any_printing = bool(printing.any())
        calm = not self.wind.enabled_gusts and not np.any(self.wind.mean)
        for k in range(k_ticks):
            rows = self.pool.gather(mission.rows(self.tick))
            self.last_rows = rows
            ref = flat_from_rows(rows, residual_acc, residual_pos)
            meas = self.measured
            state = FleetState(meas.position, meas.velocity, meas.rotation, meas.angular_velocity)
            thrust, _ = self.controller.compute(state, ref)
            if not alive.all():
                thrust = np.where(alive[:, None], thrust, 0.0)
            d.ctrl[idx.ctrl] = thrust
            if not calm or self.config.scenario.wind.drag_area > 0:
                self.wind.step(self.dt)
                force = self.wind.force(self.vel)
                if any_pinned:
                    force = np.where(pinned[:, None], 0.0, force)
                d.xfrc_applied[idx.body, 0:3] = force
            if any_printing:
                flow = np.where(printing, rows[:, FLOW], 0.0) * self.dt
                vol[k] = np.minimum(flow, np.maximum(self.material - vol.sum(axis=0), 0.0))
            if any_pinned:
                self._pin(pinned)
            mujoco.mj_step(m, d, self.nstep)
            self.tick += 1
            self.time = self.tick * self.dt
            self._read_state()
            nozzles[k + 1] = self.nozzle
            self.measured = self._measure()
        return self._after_step(nozzles, vol, chunk, t0)

    def _bad_count(self) -> int:
        w = self.data.warning
        return int(sum(w[int(k)].number for k in _BAD_WARNINGS))

    def _pin(self, pinned: np.ndarray) -> None:
        """Hold docked UAVs on their dock and failed ones where they failed."""
        d, idx = self.data, self.index
        q = np.where((self.mission.held & (self.failure == 0))[:, None], self._dock_qpos, self.pinned_qpos)
        d.qpos[idx.qpos[pinned]] = q[pinned]
        d.qvel[idx.qvel[pinned]] = 0.0
        if self._any_arm:
            arm = pinned & self._has_arm
            d.qpos[idx.arm_qpos[arm]] = self._tilt
            d.qvel[idx.arm_qvel[arm]] = 0.0

    def _after_step(self, nozzles: np.ndarray, vol: np.ndarray, chunk: np.ndarray, t0: float) -> dict:
        new = self.deposition.deposit(nozzles, vol, chunk, t0, self.dt)
        if len(new):
            self.grid.add(self.deposition.centre[new])
        used = vol.sum(axis=0)
        self.material = np.maximum(self.material - used, 0.0)
        self.extruded += used
        if self.config.scenario.payload_mass_falls and used.any():
            self.tank.set(self.material)
            if self.time >= self._next_mass_update:
                self.controller.set_params(VehicleParams.from_fleet(self.config.fleet, material_m3=self.material,
                                                                    n=self.n))
                self._next_mass_update = self.time + MASS_UPDATE_S
        # failures of the UAVs in flight
        flying = self.mission.flying & self.alive
        fc = self.config.scenario.failure
        self._steps += 1
        if self._steps % self.failure_every == 0 or not np.isfinite(self.pos).all():
            code = detect_failures(self.shape, fc, self.pos, self.rot, self.nozzle,
                                   flying, self.grid, nozzle_from_rows(self.last_rows),
                                   fc.ground_penetration, fc.ground_drop)
        else:
            code = np.zeros(self.n, dtype=np.int64)
        # MuJoCo resets the data itself when qpos, qvel or qacc go bad, so its warning counters tell
        bad = self._bad_count()
        finite = bad == self._bad and np.isfinite(self.data.qpos).all() and np.isfinite(self.data.qvel).all()
        self._bad = bad
        failed_now = np.flatnonzero(code != Failure.NONE)
        abandoned: list[int] = []
        for u in failed_now:
            self.failure[u] = code[u]
            self.failure_time[u] = self.time
            self.failure_chunk[u] = self.mission.chunk[u]
            abandoned += self.mission.fail(int(u), self.time)
            self.deposition.finish()
            self.pinned_qpos[u] = np.where(np.isfinite(self.data.qpos[self.index.qpos[u]]),
                                           self.data.qpos[self.index.qpos[u]], self.pinned_qpos[u])
        if not finite or np.any(code == Failure.NAN_STATE):
            self.nan_reason = f"non-finite MuJoCo state at t = {self.time:.3f} s" + (
                f" (UAV {', '.join(map(str, np.flatnonzero(code == Failure.NAN_STATE)))})"
                if np.any(code == Failure.NAN_STATE) else "")
        events = self.mission.update(self.tick, self.time) if not self.nan_reason else []
        return {"beads": new, "failed": failed_now, "abandoned": abandoned, "events": events}

    # -- views -----------------------------------------------------------------------------
    def reference_nozzle(self, ahead: np.ndarray | None = None) -> np.ndarray:
        """Reference nozzle positions: now (N, 3), or ``ahead`` ticks ahead (N, L, 3)."""
        if ahead is None:
            return nozzle_from_rows(self.pool.gather(self.mission.rows(self.tick)))
        return nozzle_from_rows(self.pool.gather(self.mission.rows(self.tick, ahead)))

    def reference_rows(self) -> np.ndarray:
        return self.pool.gather(self.mission.rows(self.tick))

    def segment(self) -> np.ndarray:
        return segment_from_rows(self.reference_rows())

    @property
    def done(self) -> bool:
        return self.mission.all_done or bool(self.nan_reason)

    def chunk_states(self) -> dict[int, str]:
        return {cid: log.state.name.lower() for cid, log in self.mission.log.items()}

    def hover_check(self) -> float:
        """Weight of the heaviest UAV over its rotors' total thrust (a sanity figure)."""
        p = VehicleParams.from_fleet(self.config.fleet, n=self.n)
        return float(np.max(p.mass * GRAVITY / (4 * p.max_thrust)))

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
