"""One MuJoCo world that advances many single-UAV simulators at once: the batched vector env's physics.

Each *lane* is an ordinary one-UAV :class:`~aerial_print_env.sim.world.FleetSim` (its mission,
deposition, part grid, support map, failures, controller, wind and sensor noise, each with its own
generator), but its UAV flies as UAV ``i`` of one shared model, and all lanes' controller ticks run
as one :func:`~aerial_print_env.sim.tick.control_tick` call and one ``mj_step`` per tick. The
lane keeps its own (tiny) MuJoCo model and data as the mirror of its UAV: :meth:`BatchWorld.load`
copies a freshly reset lane into the world, and every step copies the UAV's ``qpos``/``qvel`` back
(so its finiteness check, failure poses and rendering see the flown state) and the world its tank
masses (and the constants ``mj_setConst`` derives from them).

Independence: contacts are off, and UAV ``i`` flies at ``offsets[i]`` (a horizontal grid
``spacing`` m apart) in the world but in its lane's own frame everywhere else (the state is read
out with the offset removed), so no position-based interaction reaches another lane; the shared
air (:mod:`~aerial_print_env.sim.aero`) acts on every lane as in :meth:`FleetSim.step`, but with no
downwash between lanes (a one-UAV episode has no other wake). The steps mirror
:meth:`FleetSim.step` line for line (``tests/envs/test_vector.py`` checks each lane's trajectory
against the single env: bit for bit at the default spacing 0, where every lane flies at the origin
(nothing couples them there: contacts are off and no wake crosses lanes); a positive spacing, for a
picture of the whole world, changes the rounding of positions and the trajectories by ~1e-9).
A lane is only ever stepped while its UAV prints (the single env's episode ends as soon
as it stops or fails), so no UAV of the world is pinned or asleep. MuJoCo resets the whole data
when any state goes non-finite, so a non-finite state ends every lane's episode (``nan_reason``).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..flight.arm import axis_angle_deg
from ..flight.kernel import OUT_WIDTH
from ..flight.kinematics import tool_axis
from .aero import AE_DOWNWASH, POINTS, aero_scalars, aero_tick, arm_bodies
from .disturbances import M_ARM, M_ARM_RATE, M_NOZZLE, M_OMEGA, M_POS, M_ROT, M_VEL, MEASURED_WIDTH, noisy_state
from .fleet_state import S_ARM, S_ARM_RATE, S_NOZZLE, S_OMEGA, S_POS, S_QUAT, S_ROT, S_VEL, STATE_WIDTH, read_fleet
from .mission import TRACK_LENGTH, TRACK_OFFSET, TRACK_START, TRACK_WIDTH
from .mjcf import FleetIndex, fleet_mjcf
from .references import EXTRUDING, NOZZLE, PATH_S, TOOL_AXIS, Track, TrackPool
from .tick import (ACT_ARM, ACT_BODY, ACT_ROTOR, ACT_WIDTH, MASK_PINNED, MASK_PRINTING, MASKS, RES_WIDTH, SC_ARM_MASS,
                   SC_DT, SC_K_DRAG, SC_L_EX, SC_L_G, SC_TILT, SC_WIDTH, control_tick, gather_columns_ahead,
                   gather_rows, step_masks)
from .world import _BAD_WARNING_IDS, _DOCKED, _FINISHED, _NO_PIN, _PRINT, FleetSim, Measured

#: model fields ``mj_setConst`` derives from the masses, copied with them: per body, per dof, per actuator
_BODY_FIELDS = ("body_mass", "body_inertia", "body_subtreemass", "body_invweight0")
_DOF_FIELDS = ("dof_invweight0", "dof_M0")
_ACT_FIELDS = ("actuator_acc0",)


def grid_offsets(n: int, spacing: float) -> np.ndarray:
    """Horizontal offsets (n, 3) of a square grid ``spacing`` m apart, lane 0 at the origin."""
    if not (math.isfinite(spacing) and spacing >= 0):
        raise ValueError(f"the lanes' spacing must be a non-negative number of metres, got {spacing!r}")
    cols = max(1, math.ceil(math.sqrt(n)))
    i = np.arange(n)
    out = np.zeros((n, 3))
    out[:, 0], out[:, 1] = spacing * (i % cols), spacing * (i // cols)
    return out


def _uav_bodies(model: mujoco.MjModel, root: int) -> np.ndarray:
    return np.flatnonzero(model.body_rootid == root)


class BatchWorld:
    """N lanes (one-UAV FleetSims of the same config) flown as N UAVs of one MuJoCo model."""

    def __init__(self, template: FleetSim, n: int, tracks: dict[int, Track], spacing: float = 0.0) -> None:
        if template.n != 1:
            raise ValueError(f"a lane holds one UAV, the template has {template.n}")
        if n < 1:
            raise ValueError(f"the batch needs at least one lane, got n={n}")
        self.n, self.spacing = n, float(spacing)
        self.offsets = grid_offsets(n, spacing)
        cfg = template.config
        fleet = cfg.fleet
        pads = self.offsets + np.asarray(template.graph.pads, float)[0]
        xml = fleet_mjcf(fleet, n_uavs=n, pads=pads, physics_rate_hz=cfg.flight.physics_rate_hz,
                         arm_mode=fleet.arm.mode, contacts=False)
        self.model = mujoco.MjModel.from_xml_string(xml)  # no sleeping: no lane's UAV is ever pinned
        self.data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, self.data, mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY,
                                                                             "hover"))
        self.index = idx = FleetIndex.from_model(self.model, n)
        lm, li = template.model, template.index
        arm = li.arm_qpos[0] >= 0
        self._lq = np.r_[li.qpos[0], [li.arm_qpos[0]] if arm else []].astype(np.int64)
        self._lv = np.r_[li.qvel[0], [li.arm_qvel[0]] if arm else []].astype(np.int64)
        self._bq = np.array([np.r_[idx.qpos[i], [idx.arm_qpos[i]] if arm else []] for i in range(n)], np.int64)
        self._bv = np.array([np.r_[idx.qvel[i], [idx.arm_qvel[i]] if arm else []] for i in range(n)], np.int64)
        if len(self._lq) != lm.nq or len(self._lv) != lm.nv:
            raise ValueError(f"a lane's model must hold its UAV alone (nq {lm.nq}, nv {lm.nv}; the UAV's"
                             f" {len(self._lq)}, {len(self._lv)})")
        self._q_off = np.zeros((n, len(self._lq)))
        self._q_off[:, 0:3] = self.offsets  # a free joint's qpos starts with the position
        self._bu = np.array([np.r_[idx.ctrl[i], [idx.arm_ctrl[i]] if idx.arm_ctrl[i] >= 0 else []]
                             for i in range(n)], np.int64)
        if self._bu.shape[1] != lm.nu:
            raise ValueError(f"a lane's model has {lm.nu} actuators, the world's UAV {self._bu.shape[1]}")
        self._lu = np.r_[li.ctrl[0], [li.arm_ctrl[0]] if li.arm_ctrl[0] >= 0 else []].astype(np.int64)
        self._lbody = _uav_bodies(lm, int(li.body[0]))
        self._bbody = np.array([_uav_bodies(self.model, int(idx.body[i])) for i in range(n)], np.int64)
        self._tank = int(li.tank_body[0])
        self._world_tank = idx.tank_body.astype(np.int64)  # lane i's tank body in the world
        self._actuators = np.empty((n, ACT_WIDTH), dtype=np.int64)
        self._actuators[:, ACT_BODY] = idx.body
        self._actuators[:, ACT_ROTOR:ACT_ROTOR + 4] = idx.ctrl
        self._actuators[:, ACT_ARM] = idx.arm_ctrl if template._follow else -1
        # the shared air (sim.aero) as FleetSim applies it, but with no downwash between lanes: each
        # lane is a one-UAV episode, whose single env has no other wake either
        self._aero = template._aero
        self._aero_scalars = aero_scalars(template.config)
        self._aero_scalars[AE_DOWNWASH] = 0.0
        self._arm_body = arm_bodies(self.model, n)
        self.airspeed = np.zeros((n, POINTS, 3))
        self._qadr = np.ascontiguousarray(idx.qpos[:, 0], dtype=np.int64)
        self._vadr = np.ascontiguousarray(idx.qvel[:, 0], dtype=np.int64)
        self._arm_q = np.ascontiguousarray(idx.arm_qpos, dtype=np.int64)
        self._arm_v = np.ascontiguousarray(idx.arm_qvel, dtype=np.int64)
        self._warnings = tuple(self.data.warning[i] for i in _BAD_WARNING_IDS)
        self._bad = self._bad_count()
        # every chunk's print track in one pool; a lane's rows are found by its chunk
        cids = sorted(tracks)
        self.pool = TrackPool([tracks[c] for c in cids])
        self._pool_offset = dict(zip(cids, self.pool.offsets))
        self._track_len = {c: len(tracks[c]) for c in cids}
        self.tick = 0  # the world's tick count; lane i's own is tick - origin[i]
        self.origin = np.zeros(n, dtype=np.int64)
        self.sims: list[FleetSim | None] = [None] * n
        self._tank_mass = np.full(n, np.nan)
        self._constants: list[np.ndarray | None] = [None] * n  # the lane's tank masses at its last mj_setConst
        # after each step, every lane's at once: the true state block (N, STATE_WIDTH), the measured
        # state, and the print tracks (N, TRACK_WIDTH) in the world's pool and tick
        self.state = np.zeros((n, STATE_WIDTH))
        self.measured: Measured | None = None
        self.track = np.zeros((n, TRACK_WIDTH), dtype=np.int64)

    def _bad_count(self) -> int:
        a, b, c = self._warnings
        return a.number + b.number + c.number

    def load(self, i: int, sim: FleetSim) -> None:
        """Put lane ``i``'s freshly reset simulator ``sim`` into the world (its UAV's state, commands,
        motor states and masses); from now on the world flies it."""
        if sim.model.nq != len(self._lq) or sim.n != 1:
            raise ValueError(f"lane {i}: the simulator must hold one UAV laid out as the world's")
        ld, d = sim.data, self.data
        d.qpos[self._bq[i]] = ld.qpos[self._lq] + self._q_off[i]
        d.qvel[self._bv[i]] = ld.qvel[self._lv]
        d.qacc_warmstart[self._bv[i]] = ld.qacc_warmstart[self._lv]
        d.ctrl[self._bu[i]] = ld.ctrl[self._lu]
        la, ba = sim.model.actuator_actadr[self._lu], self.model.actuator_actadr[self._bu[i]]
        d.act[ba[ba >= 0]] = ld.act[la[la >= 0]]
        d.xfrc_applied[self._bbody[i]] = ld.xfrc_applied[self._lbody]
        self._copy_masses(i, sim)
        self.origin[i] = self.tick - sim.tick
        self.sims[i] = sim

    def _copy_masses(self, i: int, sim: FleetSim) -> None:
        lm, m = sim.model, self.model
        for f in _BODY_FIELDS:
            getattr(m, f)[self._bbody[i]] = getattr(lm, f)[self._lbody]
        for f in _DOF_FIELDS:
            getattr(m, f)[self._bv[i]] = getattr(lm, f)[self._lv]
        for f in _ACT_FIELDS:
            getattr(m, f)[self._bu[i]] = getattr(lm, f)[self._lu]
        self._tank_mass[i] = lm.body_mass[self._tank]
        self._constants[i] = sim.tank._last

    def _track_block(self, sims: list[FleetSim]) -> np.ndarray:
        """The lanes' mission track rows (N, TRACK_WIDTH) moved into the world's pool and tick."""
        out = np.empty((self.n, TRACK_WIDTH), dtype=np.int64)
        for i, s in enumerate(sims):
            ms = s.mission
            cid = int(ms.chunk[0])
            row = ms.track[0]
            rel = int(row[TRACK_OFFSET]) - ms.print_offset.get(cid, -1)
            if cid not in self._pool_offset or rel < 0 or rel + int(row[TRACK_LENGTH]) > self._track_len[cid]:
                raise RuntimeError(f"lane {i} is not on a print track (chunk {cid}): the batch flies printing"
                                   " UAVs only")
            out[i, TRACK_OFFSET] = self._pool_offset[cid] + rel
            out[i, TRACK_START] = row[TRACK_START] + self.origin[i]
            out[i, TRACK_LENGTH] = row[TRACK_LENGTH]
        return out

    def step(self, residual: np.ndarray | None) -> list[dict]:
        """Advance every lane one policy step with the residual block (N, RES_WIDTH) (None: zero), as
        each lane's ``FleetSim.step`` would; each lane's step report."""
        sims = self.sims
        if any(s is None for s in sims):
            raise RuntimeError("every lane must be loaded before the world steps")
        for i, s in enumerate(sims):
            if s.nan_reason:
                raise RuntimeError(f"lane {i}: the episode has ended ({s.nan_reason}); reset it")
        n, s0 = self.n, sims[0]
        k_ticks, dt = s0.ticks_per_step, s0.dt
        d, m = self.data, self.model
        phase = np.concatenate([s.mission.phase for s in sims])
        failure = np.concatenate([s.failure for s in sims])
        masks = np.empty((MASKS, n), dtype=bool)
        step_masks(phase, failure, _DOCKED, _FINISHED, _PRINT, masks)
        if masks[MASK_PINNED].any():
            raise RuntimeError(f"lanes {np.flatnonzero(masks[MASK_PINNED]).tolist()} are docked, finished or"
                               " failed: the batch flies printing UAVs only")
        printing = masks[MASK_PRINTING]
        self.track = track = self._track_block(sims)
        nozzles = np.empty((k_ticks + 1, n, 3))
        nozzles[0] = np.concatenate([s.nozzle for s in sims])
        vol = np.zeros((k_ticks, n))
        chunk = np.empty((k_ticks, n), dtype=np.int64)
        chunk[:] = np.concatenate([s.mission.chunk for s in sims])
        ref_s = np.empty((k_ticks, n))
        t0 = [s.time for s in sims]
        if residual is None:
            residual = np.zeros((n, RES_WIDTH))
        laws = [s.controller.kernel_arguments() for s in sims]
        P = np.concatenate([a[0] for a in laws])
        integral = np.concatenate([a[2] for a in laws])
        saturated = np.concatenate([a[3] for a in laws])
        law = (P, laws[0][1], integral, saturated)  # the gains come from the shared flight config
        mj = (d.ctrl, d.xfrc_applied, d.qpos, d.qvel)
        scalars = np.empty(SC_WIDTH)
        scalars[SC_TILT], scalars[SC_DT] = float(s0._tilt), dt
        # a lane without drag has a calm wind and no drag area, so its k_drag is 0 as well
        scalars[SC_K_DRAG] = s0._k_drag if not self._aero else 0.0  # with the shared air, aero_tick applies it
        scalars[SC_ARM_MASS], scalars[SC_L_EX], scalars[SC_L_G] = s0._arm_scalars
        gusty = [i for i, s in enumerate(sims) if s._drag and s.wind.enabled_gusts]
        wind = np.concatenate([s.wind.field() for s in sims])
        material = np.concatenate([s.material for s in sims])
        meas = [s.measured for s in sims]
        measured = (np.concatenate([x.position for x in meas]), np.concatenate([x.velocity for x in meas]),
                    np.concatenate([x.rotation for x in meas]), np.concatenate([x.angular_velocity for x in meas]))
        true_vel = np.concatenate([s.vel for s in sims])
        if self._aero:  # the true state (world frame) that the shared air acts on
            air_pos = np.concatenate([s.pos for s in sims]) + self.offsets
            air_rot, air_omega = np.concatenate([s.rot for s in sims]), np.concatenate([s.omega for s in sims])
            air_arm = np.concatenate([s.arm_angle for s in sims])
            air_arm_rate = np.concatenate([s.arm_rate for s in sims])
        noisy = s0.noise.enabled
        arm_cfg = s0.config.fleet.arm
        pin_q, pin_val, pin_v, pin_arm_q, pin_arm_v = _NO_PIN
        pins = (pin_q, pin_v, pin_arm_q, pin_arm_v)
        pool = self.pool.data
        for k in range(k_ticks):
            rows = np.empty((n, pool.shape[1]))
            out = np.empty((n, OUT_WIDTH))
            if gusty:
                wind = wind.copy()
                for i in gusty:
                    sims[i].wind.step(dt)
                    wind[i] = sims[i].wind.field()[0]
            control_tick(pool, track, self.tick, residual, measured, law, out, rows, masks, self._actuators, mj,
                         pins, pin_val, wind, true_vel, material, vol, scalars, k)
            if self._aero:
                aero_tick(air_pos, true_vel, air_rot, air_omega, air_arm, air_arm_rate, wind, d.ctrl, self._actuators,
                          masks[MASK_PINNED], self._arm_body, d.xfrc_applied, self._aero_scalars, self.airspeed)
            ref_s[k] = rows[:, PATH_S]
            mujoco.mj_step(m, d, s0.nstep)
            self.tick += 1
            st = np.empty((n, STATE_WIDTH))
            read_fleet(d.qpos, d.qvel, self._qadr, self._vadr, self._arm_q, self._arm_v, float(s0._tilt),
                       arm_cfg.length_to_joint, arm_cfg.length_to_nozzle, st)
            st[:, S_POS] -= self.offsets
            st[:, S_NOZZLE] -= self.offsets
            rot = st[:, S_ROT].reshape(n, 3, 3)
            true_vel = st[:, S_VEL]
            if self._aero:
                air_pos, air_rot, air_omega = st[:, S_POS] + self.offsets, rot, np.ascontiguousarray(st[:, S_OMEGA])
                air_arm, air_arm_rate = np.ascontiguousarray(st[:, S_ARM]), np.ascontiguousarray(st[:, S_ARM_RATE])
            nozzles[k + 1] = st[:, S_NOZZLE]
            if noisy:
                z = np.concatenate([s.noise.draw() for s in sims])
                mo = np.empty((n, MEASURED_WIDTH))
                noisy_state(st[:, S_POS], st[:, S_VEL], rot, st[:, S_OMEGA], np.ascontiguousarray(st[:, S_ARM]),
                            np.ascontiguousarray(st[:, S_ARM_RATE]), z,
                            float(arm_cfg.length_to_joint), float(arm_cfg.length_to_nozzle), mo)
                measured = (mo[:, M_POS], mo[:, M_VEL], mo[:, M_ROT].reshape(n, 3, 3), mo[:, M_OMEGA])
            else:
                mo = None
                measured = (st[:, S_POS], st[:, S_VEL], rot, st[:, S_OMEGA])
        bad = self._bad_count() != self._bad
        self._bad = self._bad_count()
        qpos = d.qpos[self._bq] - self._q_off
        qvel = d.qvel[self._bv]
        if bad:  # MuJoCo has reset the whole data: no lane's state is its own any more
            qpos[:] = np.nan
        for i, s in enumerate(sims):
            sl = slice(i, i + 1)
            s.tick += k_ticks
            s.time = s.tick * s.dt
            s.pos, s.vel, s.omega, s.quat = st[sl, S_POS], st[sl, S_VEL], st[sl, S_OMEGA], st[sl, S_QUAT]
            s.rot = rot[sl]
            s.arm_angle, s.arm_rate, s.nozzle = st[sl, S_ARM], st[sl, S_ARM_RATE], st[sl, S_NOZZLE]
            if mo is None:
                s.measured = Measured(s.pos, s.vel, s.rot, s.omega, s.arm_angle, s.arm_rate, s.nozzle)
            else:
                s.measured = Measured(mo[sl, M_POS], mo[sl, M_VEL], mo[sl, M_ROT].reshape(1, 3, 3), mo[sl, M_OMEGA],
                                      mo[sl, M_ARM], mo[sl, M_ARM_RATE], mo[sl, M_NOZZLE])
            s.last_rows = rows[sl]
            s.data.qpos[self._lq] = qpos[i]
            s.data.qvel[self._lv] = qvel[i]
            a = laws[i]
            a[0][:] = P[sl]
            a[2][:] = integral[sl]
            a[3][:] = saturated[sl]
        self._score_axis(printing, rows, rot, st[:, S_ARM])
        reports = []
        for i, s in enumerate(sims):
            lane = slice(i, i + 1)
            reports.append(s._after_step(np.ascontiguousarray(nozzles[:, lane]), np.ascontiguousarray(vol[:, lane]),
                                         np.ascontiguousarray(chunk[:, lane]), t0[i], bool(printing[i]),
                                         np.ascontiguousarray(ref_s[:, lane])))
            lm = s.model
            if s.tank._last is not self._constants[i]:  # mj_setConst ran: its derived constants too
                self._copy_masses(i, s)
            elif lm.body_mass[self._tank] != self._tank_mass[i]:  # the payload changed its tank
                wt = self._world_tank[i]
                m.body_mass[wt] = self._tank_mass[i] = lm.body_mass[self._tank]
                m.body_inertia[wt] = lm.body_inertia[self._tank]
        self.state = st
        if mo is None:
            self.measured = Measured(st[:, S_POS], st[:, S_VEL], rot, st[:, S_OMEGA], st[:, S_ARM], st[:, S_ARM_RATE],
                                     st[:, S_NOZZLE])
        else:
            self.measured = Measured(mo[:, M_POS], mo[:, M_VEL], mo[:, M_ROT].reshape(n, 3, 3), mo[:, M_OMEGA],
                                     mo[:, M_ARM], mo[:, M_ARM_RATE], mo[:, M_NOZZLE])
        return reports

    def reference_rows(self) -> np.ndarray:
        """Every lane's reference row (N, width) now on the print track it flew this step, one gather
        (a lane whose step ended its print has moved on: ask its own simulator)."""
        rows = np.empty((self.n, self.pool.data.shape[1]))
        gather_rows(self.pool.data, self.track, self.tick, rows)
        return rows

    def reference_nozzle(self, ahead: np.ndarray) -> np.ndarray:
        """Every lane's reference nozzle ``ahead`` ticks ahead (N, L, 3) on that track, one gather."""
        out = np.empty((self.n, len(ahead), 3))
        gather_columns_ahead(self.pool.data, self.track, self.tick, ahead, NOZZLE.start, out)
        return out

    def _score_axis(self, printing: np.ndarray, rows: np.ndarray, rot: np.ndarray, arm: np.ndarray) -> None:
        """:meth:`FleetSim._score_axis` of every lane at once (the same per-UAV arithmetic)."""
        on = printing & (rows[:, EXTRUDING] > 0.5)
        if not on.any():
            return
        flown = tool_axis(rot[on], arm[on])
        planned = rows[on][:, TOOL_AXIS]
        err = axis_angle_deg(flown, planned / np.linalg.norm(planned, axis=1, keepdims=True))
        for e, i in zip(err, np.flatnonzero(on)):
            s = self.sims[i]
            s.axis_sq[0] += e ** 2
            s.axis_count[0] += 1
            s.axis_max[0] = np.maximum(s.axis_max[0], e)

    def uav_position(self, i: int) -> np.ndarray:
        """Lane ``i``'s UAV position in the world (its own frame plus its offset), m."""
        return self.data.qpos[self._bq[i][:3]].copy()
