"""One MuJoCo world that advances many single-UAV simulators at once: the batched vector env's physics.

Each *lane* is an ordinary one-UAV :class:`~aerial_print_env.sim.world.FleetSim` (its mission,
deposition, part grid, support map, failures, controller, wind and sensor noise, each with its own
generator), but its UAV flies as UAV ``i`` of one shared model, and all lanes' controller ticks run
as one :func:`~aerial_print_env.sim.tick.control_tick` call and one ``mj_step`` per tick.
:meth:`BatchWorld.load` copies a freshly reset lane into the world (its UAV's state, commands, motor
states, masses and the constants ``mj_setConst`` derives from them).

The world's arrays are the source of truth between steps: the lanes' true and measured state, print
tracks, winds, phases, failures and times (N rows each), and the state that the lane's own objects
keep is a row of a world array that they view (the controller's integral and saturation state, the
material and extruded volume, the deposition's per-UAV state, the tool-axis sums, the gusts' OU
states), so that nothing is gathered or scattered per lane in a step. After the ticks, one compiled
call lays every lane's beads (:func:`lay_lanes`, each lane's own ``lay_beads``) and one the tanks
(the tank body's mass into the world, the lane's own ``PayloadFollower`` only when ``mj_setConst``
or its controller's mass model is due); a lane's own code then runs only on the steps where it has
something to do: its beads settle, its failure check is due (screened first on the world's arrays
with the compiled check of ``FleetSim._failure_codes``; ``_after_deposit`` runs if a UAV fails),
its print track ends, or a state is not finite. A lane's simulator (its state attributes, tick and
time, reference rows and the ``qpos``/``qvel`` of its own tiny MuJoCo model) holds the flown state
once synced (:meth:`BatchWorld.sync`): for the steps its own code runs, and on demand (an
episode's end, rendering).

Independence: contacts are off, and UAV ``i`` flies at ``offsets[i]`` (a horizontal grid
``spacing`` m apart) in the world but in its lane's own frame everywhere else (the state is read
out with the offset removed), so no position-based interaction reaches another lane; the shared
air (:mod:`~aerial_print_env.sim.aero`) acts on every lane as in :meth:`FleetSim.step`, but with no
downwash between lanes (a one-UAV episode has no other wake). The steps mirror
:meth:`FleetSim.step` line for line (``tests/envs/test_vector.py`` checks each lane's trajectory
against the single env). With ``rotor_wrench="sites"`` (a site actuator per rotor, as the lane's own
model) that is bit for bit at the default spacing 0, where every lane flies at the origin (nothing
couples them there: contacts are off and no wake crosses lanes); the default ``"collective"`` hands
MuJoCo each UAV's summed thrust at its body origin and the rotors' torques on its free joint
(:mod:`~aerial_print_env.sim.mjcf`, :func:`~aerial_print_env.sim.mjcf.collective_thrust` after each
control tick): the same wrench rounded differently, so the lanes are the single env's to 1e-9 (to
1e-7 in ``windy``, where the rotor allocation's limits amplify rounding), and MuJoCo's transmission,
which costs site actuators x DoFs, a quarter as much (``benchmarks/mujoco_share.py``). A positive
spacing, for a picture of the whole world, changes the rounding of positions and the trajectories
by ~1e-9 as well.
A lane is only ever stepped while its UAV prints (the single env's episode ends as soon
as it stops or fails), so no UAV of the world is pinned or asleep. MuJoCo resets the whole data
when any state goes non-finite, so a non-finite state ends every lane's episode (``nan_reason``).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numba import njit

from ..flight.kernel import OUT_WIDTH
from .aero import AE_DOWNWASH, POINTS, aero_scalars, aero_tick, arm_bodies
from .disturbances import gust_step
from .disturbances import (M_ARM, M_ARM_RATE, M_NOZZLE, M_OMEGA, M_POS, M_ROT, M_VEL, MEASURED_WIDTH, NOISE_WIDTH,
                           noisy_state)
from .axis_score import score_axis
from .deposition import extrusion_state, lay_beads
from .failures import failure_kernel
from .fleet_state import S_ARM, S_ARM_RATE, S_NOZZLE, S_OMEGA, S_POS, S_QUAT, S_ROT, S_VEL, STATE_WIDTH, read_fleet
from .mission import TRACK_LENGTH, TRACK_OFFSET, TRACK_START, TRACK_WIDTH
from .force_sensor import StepForce, fed_forward, reading_key, step_acceleration, tick_reading, vehicle_masses
from .mjcf import FleetIndex, collective_thrust, fleet_mjcf, tank_masses
from .references import EXTRUDING, NOZZLE, PATH_S, TOOL_AXIS, Track, TrackPool, nozzle_from_rows
from .tick import (ACT_ARM, ACT_BODY, ACT_ROTOR, ACT_WIDTH, MASK_PINNED, MASK_PRINTING, MASKS, RES_ACC, RES_WIDTH,
                   SC_ARM_MASS, SC_DT, SC_K_DRAG, SC_L_EX, SC_L_G, SC_TILT, SC_WIDTH, all_finite, control_tick,
                   gather_columns_ahead, gather_rows, step_masks)
from .world import (_BAD_WARNING_IDS, _DOCKED, _FINISHED, _NO_FAILURE, _NO_PIN, _NONE_FAILED, _PRINT, FleetSim,
                    Measured)

_ONE_TRUE, _ONE_FALSE = np.ones(1, dtype=bool), np.zeros(1, dtype=bool)  # a printing UAV: checked, no obstacle
#: model fields ``mj_setConst`` derives from the masses, copied with them: per body, per dof, per actuator
#: (a lane's rotor ``actuator_acc0`` is its site actuator's; with the collective thrust the world's
#: rotors are joint actuators and its thrust keeps its own: MuJoCo reads acc0 only for muscles)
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
    """N lanes (one-UAV FleetSims of the same config) flown as N UAVs of one MuJoCo model (``rotor_wrench``:
    how the model hands MuJoCo the rotors' wrench, see the module docstring)."""

    def __init__(self, template: FleetSim, n: int, tracks: dict[int, Track], spacing: float = 0.0,
                 rotor_wrench: str = "collective") -> None:
        if template.n != 1:
            raise ValueError(f"a lane holds one UAV, the template has {template.n}")
        if n < 1:
            raise ValueError(f"the batch needs at least one lane, got n={n}")
        self.n, self.spacing = n, float(spacing)
        self.offsets = grid_offsets(n, spacing)
        self._spaced = bool(np.any(self.offsets != 0.0))  # at spacing 0 the offsets are skipped (all 0.0)
        cfg = template.config
        fleet = cfg.fleet
        pads = self.offsets + np.asarray(template.graph.pads, float)[0]
        xml = fleet_mjcf(fleet, n_uavs=n, pads=pads, physics_rate_hz=cfg.flight.physics_rate_hz,
                         arm_mode=fleet.arm.mode, contacts=False, rotor_wrench=rotor_wrench)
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
        # rotor_wrench "collective": every lane's thrust actuator, commanded the sum of its rotors'
        self.rotor_wrench = rotor_wrench
        self._collective = rotor_wrench == "collective"
        self._rotors = np.ascontiguousarray(idx.ctrl, dtype=np.int64)
        self._thrust = np.ascontiguousarray(idx.thrust, dtype=np.int64)
        self._t_max = float(self.model.actuator_ctrlrange[idx.ctrl[0, 0], 1])  # the rotors' range, as MuJoCo has it
        adr = self.model.actuator_actadr  # the motor-lag states (-1: none)
        self._rotor_act, self._thrust_act = adr[self._rotors], adr[self._thrust]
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
        # every chunk's print track in one pool; a lane's rows are found by its chunk
        cids = sorted(tracks)
        self.pool = TrackPool([tracks[c] for c in cids])
        self._pool_offset = dict(zip(cids, self.pool.offsets))
        self._track_len = {c: len(tracks[c]) for c in cids}
        self.tick = 0  # the world's tick count; lane i's own is tick - origin[i]
        self.origin = np.zeros(n, dtype=np.int64)
        self.sims: list[FleetSim | None] = [None] * n
        self.step_force = StepForce(n)  # every lane's force-sensor sum over the step's ticks
        self.tick_force = np.zeros((n, 3))  # every lane's force-sensor reading of its last tick
        # every lane's force-sensor error of its episode (set as the lane loads): on or off, and its bias
        self._err_on, self._err_bias = np.zeros(n, bool), np.zeros((n, 3))
        # the lanes' state between steps, every lane's at once (the source of truth; a lane's own
        # simulator holds it once synced, see ``sync``): the true state (N, STATE_WIDTH), the measured
        # state, the print tracks (N, TRACK_WIDTH) in the world's pool and tick, the wind, the chunk
        self.state = np.zeros((n, STATE_WIDTH))
        self.measured = Measured(*(np.zeros(sh) for sh in ((n, 3), (n, 3), (n, 3, 3), (n, 3), n, n, (n, 3))))
        self.track = np.zeros((n, TRACK_WIDTH), dtype=np.int64)
        self._wind = np.zeros((n, 3))
        self._gusty = np.zeros(n, bool)
        self._gusty_lanes = np.zeros(0, dtype=np.int64)  # np.flatnonzero(self._gusty)
        # the gusty lanes' OU states (their winds' ``shared`` and ``own`` view these rows), mean winds
        # and discretisation factors, stepped for every lane in one call per tick
        self._gust_shared, self._gust_own, self._gust_mean = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
        self._gust_ab = np.zeros((2, n))
        self.chunk = np.zeros(n, dtype=np.int64)
        self._t_step = np.zeros(n)
        # every lane's phase, failure code, time and whether its episode ended on a non-finite state,
        # and whether it failed, after the last step (a lane's own code changes them only on the steps
        # it runs: these rows are then taken from it)
        self.phase = np.zeros(n, dtype=np.int64)
        self.failure = np.zeros(n, dtype=np.int64)
        self.time = np.zeros(n)
        self.nan = np.zeros(n, bool)
        self.failed = np.zeros(n, bool)
        self._payload_next = np.zeros(n)
        # the arrays the lanes' own objects view (rows of these): the controllers' packed parameters
        # (copied when replaced), integral and saturation state; material and extruded volume;
        # the depositions' per-UAV state; the tool-axis sums
        template_law = template.controller.kernel_arguments()
        self._P = np.zeros((n, template_law[0].shape[1]))
        self._P_source: list[np.ndarray | None] = [None] * n
        self._gains = template_law[1]  # from the shared flight config
        self._integral = np.zeros((n, 3))
        self._saturated = np.zeros(n, bool)
        self.material = np.zeros(n)
        self.extruded = np.zeros(n)
        self._dep = {f: np.zeros((n, *sh), dt) for f, sh, dt in _DEP_STATE}
        self._axis = (np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n))
        # the tanks as TankMass keeps them, per lane (its mass at its last mj_setConst, its inertia per kg)
        self._tank_last = np.zeros(n)
        self._tank_ipk = np.zeros((n, 3))
        self._capacity = np.zeros(n)
        self._constants: list[np.ndarray | None] = [None] * n  # the lane's tank masses at its last mj_setConst
        self._dirty = set(range(n))  # lanes whose track, state or wind must be taken from their simulator
        self._last: tuple | None = None  # the last step's arrays, for ``sync``
        self._synced = np.ones(n, bool)
        self._params_due = set(range(n))  # lanes whose controller may have new packed parameters
        self._scalars: np.ndarray | None = None  # the tick's scalars, from the lanes' shared config (first step)
        #: the last step's new beads of every lane (centre, chunk, lane, volume, ref; lane by lane), as
        #: each lane's deposition recorded them, or None (none, or a lane's own code reported beads)
        self.bead_block: tuple | None = None
        self._screens: dict[int, tuple] = {}  # per lane: its simulator, its failure check's constants and scratch

    def _bad_count(self) -> int:
        a, b, c = self._warnings
        return a.number + b.number + c.number

    def load(self, i: int, sim: FleetSim) -> None:
        """Put lane ``i``'s freshly reset simulator ``sim`` into the world (its UAV's state, commands,
        motor states and masses); from now on the world flies it, and its controller's integral state,
        material, deposition state and tool-axis sums are rows of the world's arrays."""
        if sim.model.nq != len(self._lq) or sim.n != 1:
            raise ValueError(f"lane {i}: the simulator must hold one UAV laid out as the world's")
        ld, d = sim.data, self.data
        d.qpos[self._bq[i]] = ld.qpos[self._lq] + self._q_off[i]
        d.qvel[self._bv[i]] = ld.qvel[self._lv]
        d.qacc_warmstart[self._bv[i]] = ld.qacc_warmstart[self._lv]
        d.ctrl[self._bu[i]] = ld.ctrl[self._lu]
        la, ba = sim.model.actuator_actadr[self._lu], self.model.actuator_actadr[self._bu[i]]
        d.act[ba[ba >= 0]] = ld.act[la[la >= 0]]
        if self._collective:  # the thrust actuator: the rotors' summed command, and motor state
            collective_thrust(d.ctrl, self._rotors[i:i + 1], self._thrust[i:i + 1], self._t_max)
            if self._thrust_act[i] >= 0:
                d.act[self._thrust_act[i]] = float(np.sum(d.act[self._rotor_act[i]]))
        self._err_on[i], self._err_bias[i] = sim.force_error.enabled, sim.force_error.bias[0]
        d.xfrc_applied[self._bbody[i]] = ld.xfrc_applied[self._lbody]
        self._copy_masses(i, sim)
        self.origin[i] = self.tick - sim.tick
        self.sims[i] = sim
        self.step_force.sum[i], self.step_force.ticks[i] = sim.step_force.sum[0], sim.step_force.ticks[0]
        self.step_force.last[i], self.tick_force[i] = sim.step_force.last[0], sim.tick_force[0]
        sl = slice(i, i + 1)
        ctrl = sim.controller
        self._integral[i], self._saturated[i] = ctrl.integral[0], ctrl._last_saturated[0]
        ctrl.integral, ctrl._last_saturated = self._integral[sl], self._saturated[sl]
        self.material[i], self.extruded[i] = sim.material[0], sim.extruded[0]
        sim.material, sim.extruded = self.material[sl], self.extruded[sl]
        dep = sim.deposition
        for f, view in self._dep.items():
            view[i] = getattr(dep, f)[0]
            setattr(dep, f, view[sl])
        for view, name in zip(self._axis, ("axis_sq", "axis_count", "axis_max")):
            view[i] = getattr(sim, name)[0]
            setattr(sim, name, view[sl])
        tank = sim.tank
        self._tank_last[i], self._tank_ipk[i], self._capacity[i] = tank._last[0], tank._inertia_per_kg[0], \
            tank.capacity[0]
        self._dirty.add(i)
        self._params_due.add(i)
        self._synced[i] = True

    def _copy_masses(self, i: int, sim: FleetSim) -> None:
        lm, m = sim.model, self.model
        for f in _BODY_FIELDS:
            getattr(m, f)[self._bbody[i]] = getattr(lm, f)[self._lbody]
        for f in _DOF_FIELDS:
            getattr(m, f)[self._bv[i]] = getattr(lm, f)[self._lv]
        for f in _ACT_FIELDS:
            getattr(m, f)[self._bu[i]] = getattr(lm, f)[self._lu]
        self._constants[i] = sim.tank._last
        self._tank_last[i] = sim.tank._last[0]

    def _take_lane(self, i: int, s: FleetSim) -> None:
        """Lane ``i``'s state, measured state, wind, chunk and print track from its simulator (after a
        load, or after its simulator's own code has run for a step)."""
        ms = s.mission
        cid = int(ms.chunk[0])
        row = ms.track[0]
        rel = int(row[TRACK_OFFSET]) - ms.print_offset.get(cid, -1)
        if cid not in self._pool_offset or rel < 0 or rel + int(row[TRACK_LENGTH]) > self._track_len[cid]:
            raise RuntimeError(f"lane {i} is not on a print track (chunk {cid}): the batch flies printing UAVs only")
        self.track[i, TRACK_OFFSET] = self._pool_offset[cid] + rel
        self.track[i, TRACK_START] = row[TRACK_START] + self.origin[i]
        self.track[i, TRACK_LENGTH] = row[TRACK_LENGTH]
        st = self.state[i]
        st[S_POS], st[S_VEL], st[S_OMEGA], st[S_QUAT] = s.pos[0], s.vel[0], s.omega[0], s.quat[0]
        st[S_ROT], st[S_ARM], st[S_ARM_RATE], st[S_NOZZLE] = s.rot[0].ravel(), s.arm_angle[0], s.arm_rate[0], \
            s.nozzle[0]
        for mine, lane in zip(self.measured, s.measured):
            mine[i] = lane[0]
        w = s.wind
        self._wind[i] = w.field()[0]
        self.phase[i], self.failure[i], self.nan[i] = s.mission.phase[0], s.failure[0], bool(s.nan_reason)
        self.time[i], self._payload_next[i] = s.time, s.payload._next
        self._gusty[i] = bool(s._drag and w.enabled_gusts)
        if self._gusty[i]:
            self._gust_shared[i], self._gust_own[i], self._gust_mean[i] = w.shared, w.own[0], w.mean
            w.shared, w.own = self._gust_shared[i], self._gust_own[i:i + 1]
            self._gust_ab[:, i] = w.discretisation(s.dt)
        self._gusty_lanes = np.flatnonzero(self._gusty).astype(np.int64)
        self.chunk[i] = cid

    def _clock(self, i: int, s: FleetSim) -> None:
        """Lane ``i``'s simulator's tick and time now (its tick counts on with the world's)."""
        s.tick = self.tick - int(self.origin[i])
        s.time = s.tick * s.dt

    def sync(self, i: int) -> None:
        """Give lane ``i``'s simulator the flown state of the last step (its state and measured state,
        reference rows, the step's force-sensor sum, and its MuJoCo mirror's ``qpos``/``qvel``, NaN
        where MuJoCo reset the world): done for the lanes whose step runs their simulator's own code,
        and for the others on demand (the end of an episode, rendering)."""
        if self._synced[i] or self._last is None:
            return
        st, rot, mo, rows, bad = self._last
        s, sl = self.sims[i], slice(i, i + 1)
        self._clock(i, s)
        s.pos, s.vel, s.omega, s.quat = st[sl, S_POS], st[sl, S_VEL], st[sl, S_OMEGA], st[sl, S_QUAT]
        s.rot = rot[sl]
        s.arm_angle, s.arm_rate, s.nozzle = st[sl, S_ARM], st[sl, S_ARM_RATE], st[sl, S_NOZZLE]
        if mo is None:
            s.measured = Measured(s.pos, s.vel, s.rot, s.omega, s.arm_angle, s.arm_rate, s.nozzle)
        else:
            s.measured = Measured(mo[sl, M_POS], mo[sl, M_VEL], mo[sl, M_ROT].reshape(1, 3, 3), mo[sl, M_OMEGA],
                                  mo[sl, M_ARM], mo[sl, M_ARM_RATE], mo[sl, M_NOZZLE])
        s.last_rows = rows[sl]
        s.step_force.sum[0], s.step_force.ticks[0] = self.step_force.sum[i], self.step_force.ticks[i]
        s.step_force.last, s.tick_force = self.step_force.last[sl].copy(), self.tick_force[sl].copy()
        s.data.xmat[self._lbody] = self.data.xmat[self._bbody[i]]  # the frames the force sensor's error turns in
        if self._gusty[i]:
            s.wind._velocity = self._wind[sl].copy()
        if bad:  # MuJoCo has reset the whole data: no lane's state is its own any more
            s.data.qpos[self._lq] = np.nan
        else:
            s.data.qpos[self._lq] = self.data.qpos[self._bq[i]] - self._q_off[i]
        s.data.qvel[self._lv] = self.data.qvel[self._bv[i]]
        self._synced[i] = True

    def step(self, residual: np.ndarray | None, feed_forward: float = 0.0) -> list[dict]:
        """Advance every lane one policy step with the residual block (N, RES_WIDTH) (None: zero) and
        the per-tick force feed-forward bound ``feed_forward`` (0: off), as each lane's
        ``FleetSim.step`` would; each lane's step report."""
        sims = self.sims
        if any(s is None for s in sims):
            raise RuntimeError("every lane must be loaded before the world steps")
        n, s0 = self.n, sims[0]
        k_ticks, dt = s0.ticks_per_step, s0.dt
        d, m = self.data, self.model
        for i in sorted(self._dirty):
            self._take_lane(i, sims[i])
        self._dirty.clear()
        if self.nan.any():
            i = int(np.flatnonzero(self.nan)[0])
            raise RuntimeError(f"lane {i}: the episode has ended ({sims[i].nan_reason}); reset it")
        masks = np.empty((MASKS, n), dtype=bool)
        step_masks(self.phase, self.failure, _DOCKED, _FINISHED, _PRINT, masks)
        if masks[MASK_PINNED].any():
            raise RuntimeError(f"lanes {np.flatnonzero(masks[MASK_PINNED]).tolist()} are docked, finished or"
                               " failed: the batch flies printing UAVs only")
        printing = masks[MASK_PRINTING]
        track = self.track
        st = self.state
        nozzles = np.empty((k_ticks + 1, n, 3))
        nozzles[0] = st[:, S_NOZZLE]
        vol = np.zeros((k_ticks, n))
        chunk = np.empty((k_ticks, n), dtype=np.int64)
        chunk[:] = self.chunk
        ref_s = np.empty((k_ticks, n))
        self._t_step[:] = self.time  # each lane's time (its simulator's, kept in step by load and step)
        P, sources = self._P, self._P_source
        for i in self._params_due:  # new vehicle parameters (a reset, the payload's mass model, own code)
            packed = sims[i].controller._packed
            if packed is not sources[i]:
                P[i], sources[i] = packed[0], packed
        self._params_due.clear()
        if residual is None:
            residual = np.zeros((n, RES_WIDTH))
        law = (P, self._gains, self._integral, self._saturated)
        mj = (d.ctrl, d.xfrc_applied, d.qpos, d.qvel)
        if self._scalars is None:  # the tick's scalars: the lanes' shared config
            scalars = self._scalars = np.empty(SC_WIDTH)
            scalars[SC_TILT], scalars[SC_DT] = float(s0._tilt), dt
            # a lane without drag has a calm wind and no drag area, so its k_drag is 0 as well
            scalars[SC_K_DRAG] = s0._k_drag if not self._aero else 0.0  # with the shared air, aero_tick applies it
            scalars[SC_ARM_MASS], scalars[SC_L_EX], scalars[SC_L_G] = s0._arm_scalars
            arm_cfg = s0.config.fleet.arm
            c = s0.config.scenario.wind.gust_shared
            self._read_scalars = (float(s0._tilt), float(arm_cfg.length_to_joint), float(arm_cfg.length_to_nozzle))
            self._gust_scalars = (math.sqrt(c), math.sqrt(1.0 - c), np.asarray(s0.wind.std, dtype=np.float64))
        scalars = self._scalars
        tilt, l_ex, l_g = self._read_scalars
        wind = self._wind  # the gusty lanes' rows are stepped in place, tick by tick
        material = self.material
        meas = self.measured
        measured = (meas.position, meas.velocity, meas.rotation, meas.angular_velocity)
        rot = st[:, S_ROT].reshape(n, 3, 3)
        true_vel = st[:, S_VEL]
        # the arrays below are views of the state block, not copies (the kernels take any strides);
        # at spacing 0 every offset is 0.0, and x - 0.0 and x + 0.0 are x: the offsets are skipped
        spaced = self._spaced
        noisy = s0.noise.enabled
        if noisy:  # every lane's sensor noise of this step's ticks, as each lane's draws would take it
            noise = np.empty((k_ticks, n, NOISE_WIDTH))
            for i, s in enumerate(sims):
                noise[:, i] = s.noise.normals(k_ticks)[:, 0]
            noise *= s0.noise.std
        pin_q, pin_val, pin_v, pin_arm_q, pin_arm_v = _NO_PIN
        pins = (pin_q, pin_v, pin_arm_q, pin_arm_v)
        pool = self.pool.data
        mo = None
        gusty = self._gusty_lanes
        if len(gusty):  # each gusty lane's normals of this step's ticks, as its wind would take them
            gz = np.zeros((k_ticks, n, 2, 3))
            for i in gusty.tolist():
                gz[:, i] = sims[i].wind.normals(k_ticks)
            g_shared, g_own, g_std = self._gust_scalars
        rows = np.empty((n, pool.shape[1]))  # each tick's rows (the last tick's are kept)
        out = np.empty((n, OUT_WIDTH))
        pinned = masks[MASK_PINNED]
        self.step_force.start()
        fed = feed_forward > 0
        if fed:  # the tick's residual block, on the acceleration residual as given
            base_acc = residual[:, RES_ACC]  # the block as given (the ticks write a copy of it)
            residual = residual.copy()
            mass = vehicle_masses(m, self.index.body)
            on, bias = self._err_on, self._err_bias
            white = np.zeros((k_ticks, n, 3))
            for i in np.flatnonzero(on).tolist():  # each lane's per-tick sensor noise, as its own step draws it
                key = reading_key(sims[i]._episode, self.tick - self.origin[i] + k_ticks)  # its reading after the step
                white[:, i] = sims[i].force_error.tick_noise(k_ticks, key)[:, 0]
        for k in range(k_ticks):
            if fed:
                residual[:, RES_ACC] = fed_forward(base_acc, self.tick_force, feed_forward)
            if len(gusty):
                lanes_gust_step(gusty, self._gust_shared, self._gust_own, gz[k], self._gust_ab[0], self._gust_ab[1],
                                g_shared, g_own, self._gust_mean, g_std, wind)
            control_tick(pool, track, self.tick, residual, measured, law, out, rows, masks, self._actuators, mj,
                         pins, pin_val, wind, true_vel, material, vol, scalars, k)
            if self._collective:
                collective_thrust(d.ctrl, self._rotors, self._thrust, self._t_max)
            if self._aero:  # the true state (world frame) that the shared air acts on
                aero_tick(st[:, S_POS] + self.offsets if spaced else st[:, S_POS], true_vel, rot, st[:, S_OMEGA],
                          st[:, S_ARM], st[:, S_ARM_RATE], wind, d.ctrl, self._actuators, pinned, self._arm_body,
                          d.xfrc_applied, self._aero_scalars, self.airspeed)
            ref_s[k] = rows[:, PATH_S]
            mujoco.mj_step(m, d, s0.nstep)
            self.step_force.add(d, self.index.body, self._arm_body)
            self.tick += 1
            st = np.empty((n, STATE_WIDTH))
            read_fleet(d.qpos, d.qvel, self._qadr, self._vadr, self._arm_q, self._arm_v, tilt, l_ex, l_g, st)
            if spaced:
                st[:, S_POS] -= self.offsets
                st[:, S_NOZZLE] -= self.offsets
            rot = st[:, S_ROT].reshape(n, 3, 3)
            true_vel = st[:, S_VEL]
            nozzles[k + 1] = st[:, S_NOZZLE]
            if fed:
                self.tick_force = tick_reading(self.step_force.last, mass, rot, bias, on, white[k])
            if noisy:
                mo = np.empty((n, MEASURED_WIDTH))
                noisy_state(st[:, S_POS], true_vel, rot, st[:, S_OMEGA], st[:, S_ARM], st[:, S_ARM_RATE], noise[k],
                            l_ex, l_g, mo)
                measured = (mo[:, M_POS], mo[:, M_VEL], mo[:, M_ROT].reshape(n, 3, 3), mo[:, M_OMEGA])
            else:
                measured = (st[:, S_POS], true_vel, rot, st[:, S_OMEGA])
        self._wind = wind
        # the counters are 0 at every step's start (the keyframe reset zeroed them, and they are cleared below)
        bad = self._bad_count() != 0
        if bad:  # MuJoCo's reset left the firing counter at 1: clear them all, so that the next event shows too
            for w in self._warnings:
                w.number = 0
        self.state = st
        if mo is None:
            self.measured = Measured(st[:, S_POS], st[:, S_VEL], rot, st[:, S_OMEGA], st[:, S_ARM], st[:, S_ARM_RATE],
                                     st[:, S_NOZZLE])
        else:
            self.measured = Measured(mo[:, M_POS], mo[:, M_VEL], mo[:, M_ROT].reshape(n, 3, 3), mo[:, M_OMEGA],
                                     mo[:, M_ARM], mo[:, M_ARM_RATE], mo[:, M_NOZZLE])
        self._last = (st, rot, mo, rows, bad)
        self._synced[:] = False
        # every lane's tick and time (tick * dt, as FleetSim.step); its simulator's clock is set when
        # its own code runs or it is synced (``_clock``)
        np.multiply(self.tick - self.origin, dt, out=self.time)
        score_axis(printing, rows, rot, st[:, S_ARM], EXTRUDING, TOOL_AXIS.start, *self._axis)
        return self._after_steps(nozzles, vol, chunk, ref_s, bad)

    def _after_steps(self, nozzles: np.ndarray, vol: np.ndarray, chunk: np.ndarray, ref_s: np.ndarray,
                     bad: bool) -> list[dict]:
        """Each lane's ``FleetSim._after_step`` (every lane prints): the beads of all lanes in one compiled
        call, the material and the tanks at once, and the failure checks and the mission's update
        through the lane's own code on the steps where it has something to do (a failure check is
        due, a track ended, a state is not finite); each lane's step report."""
        sims, n = self.sims, self.n
        s0 = sims[0]
        self.failed[:] = False
        dep = self._dep
        beads = lay_lanes(nozzles, vol, chunk, ref_s, self._t_step, s0.dt, s0.deposition.spacing, dep["arc"],
                          dep["pending"], dep["last_pos"], dep["last_time"], dep["last_chunk"], dep["last_ref"],
                          dep["extruding"])
        counts = beads[-1]
        if counts[0] < 0:
            raise ValueError("extruded volumes must be finite and >= 0")
        ends = np.cumsum(counts).tolist()  # lane i's beads: ends[i] to ends[i + 1] (the status counts[0] is 0)
        idle = (~dep["extruding"] & ~(dep["pending"] > 0)).tolist()
        # each lane's vol.sum(axis=0) over its own (K, 1) block: below 8 ticks numpy adds in order either way
        used = vol.sum(axis=0) if len(vol) < 8 else np.array([np.ascontiguousarray(vol[:, i:i + 1]).sum(axis=0)[0]
                                                              for i in range(n)])
        np.maximum(self.material - used, 0.0, out=self.material)
        self.extruded += used
        payload = self._tanks(used) if s0.config.scenario.payload_mass_falls else ()
        finite = not bad and all_finite(self.data.qpos, self.data.qvel)
        st, rot, _, rows, _ = self._last
        due = (self.tick - self.track[:, TRACK_START] >= self.track[:, TRACK_LENGTH] - 1).tolist()
        reports = []
        own_beads = False  # a lane's own code reported beads: the bead block is left to the caller
        for i, s in enumerate(sims):
            d = s.deposition
            d._idle = idle[i]
            new = _NONE_FAILED
            a, b = ends[i], ends[i + 1]
            if b > a:
                start = d.count
                d._append(beads[0][a:b], beads[1][a:b], beads[2][a:b], beads[3][a:b], np.zeros(b - a, np.int64),
                          beads[4][a:b])
                new = np.arange(start, d.count)
                s.last_rows = rows[i:i + 1]
                s._settle(start)
            if i in payload:
                self._clock(i, s)
                s.payload.update(s.material, s.time)
                self._payload_next[i] = s.payload._next
                self._params_due.add(i)
                if s.tank._last is not self._constants[i]:  # mj_setConst ran: its derived constants too
                    self._copy_masses(i, s)
            quiet = finite and not due[i] and not s.falling[0]
            if quiet and not (s._steps + 1) % s.failure_every:  # a failure check: screen it here first
                quiet = self._screen(i, s, st, rot, rows)
            if quiet:
                s._steps += 1  # all that _after_deposit does on such a step
                reports.append({"beads": new, "failed": _NONE_FAILED, "abandoned": [], "events": []})
            else:
                self.sync(i)
                report = s._after_deposit(new)
                self._params_due.add(i)
                reports.append(report)
                own_beads = own_beads or len(report["beads"]) > 0
                if report["events"] or len(report["failed"]) or s.nan_reason:
                    self._dirty.add(i)
                    self.phase[i], self.failure[i], self.nan[i] = s.mission.phase[0], s.failure[0], bool(s.nan_reason)
                    self.failed[i], self.chunk[i] = len(report["failed"]) > 0, s.mission.chunk[0]
        self.bead_block = None
        if not own_beads and ends[-1] > 0:  # the lanes' new beads as the deposits recorded them, lane by lane
            self.bead_block = (beads[0], beads[3], beads[5], beads[1], beads[4])
        return reports

    def _screen(self, i: int, s: FleetSim, st: np.ndarray, rot: np.ndarray, rows: np.ndarray) -> bool:
        """Whether lane ``i``'s due failure check finds nothing: ``s._failure_codes`` of its one UAV,
        which prints and is alive (the step's masks), so it is checked and no obstacle, straight
        through the compiled check with the lane's constants kept (the same inputs, the same code)."""
        args = self._screens.get(i)
        if args is None or args[0] is not s:
            fc, shape = s.failure_config, s.shape
            consts = (shape.fixed, shape.fixed_radius, shape.arm_fraction, float(shape.arm_radius),
                      float(shape.exempt_near_nozzle), float(fc.site_radius), float(fc.ceiling),
                      math.cos(math.radians(fc.max_tilt_deg)), float(fc.ground_penetration), float(fc.ground_drop))
            scratch = (np.empty((1, len(shape.fixed) + len(shape.arm_fraction), 3)), np.zeros(1, dtype=np.int64),
                       np.full(1, -1, dtype=np.int64))
            args = self._screens[i] = (s, consts, scratch)
        _, consts, (centres, code, other) = args
        grid, sl = s.grid, slice(i, i + 1)
        failure_kernel(st[sl, S_POS], rot[sl], st[sl, S_NOZZLE], _ONE_TRUE, _ONE_FALSE, nozzle_from_rows(rows[sl]),
                       True, *consts, grid.occ, np.asarray(grid.lo, dtype=np.float64), float(grid.voxel),
                       bool(grid.any), centres, code, other)
        return bool(code[0] == _NO_FAILURE)

    def _tanks(self, used: np.ndarray) -> set[int]:
        """The tanks of every lane that used material, as each lane's ``PayloadFollower.update`` sets
        them, written into the world's model at once; the lanes whose own update must run (a tank
        changed enough for ``mj_setConst``, or its controller's mass model is due)."""
        on = used != 0  # ``used.any()`` per lane (NaN too)
        mass = np.empty(self.n)
        empty, density, fraction = self.sims[0].tank._constants
        status = tank_masses(self.material, self._capacity, empty, density, self._tank_ipk, self.model.body_mass,
                             self.model.body_inertia, self._world_tank, self._tank_last, fraction, mass)
        if status < 0:  # a lane's own update names the problem
            return set(np.flatnonzero(on).tolist())
        return set(np.flatnonzero(tanks_due(used, mass, self._tank_last, fraction, self.time,
                                            self._payload_next)).tolist())

    def uav_position(self, i: int) -> np.ndarray:
        """Lane ``i``'s UAV position in the world (its own frame plus its offset), m."""
        return self.data.qpos[self._bq[i][:3]].copy()

    def external_acceleration(self) -> np.ndarray:
        """Every lane's mean external force of the last policy step over its UAV's mass (N, 3), m/s^2,
        world frame (:mod:`aerial_print_env.sim.force_sensor`), each lane's with its own simulator's
        sensor error; 0 for a lane not stepped since its reset."""
        f = self.step_force
        out = step_acceleration(self.model, self.index.body, f)
        for i, s in enumerate(self.sims):
            if s is not None and s.force_error.enabled:
                rot = self.data.xmat[self.index.body[i]].reshape(1, 3, 3)
                out[i] = s.force_error.read(out[i:i + 1], rot, f.ticks[i:i + 1],
                                            reading_key(s._episode, self.tick - self.origin[i]))[0]
        return out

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



#: a deposition's per-UAV state that the world keeps for every lane (name, shape per lane, dtype)
_DEP_STATE = (("arc", (), np.float64), ("pending", (), np.float64), ("last_pos", (3,), np.float64),
              ("last_time", (), np.float64), ("last_chunk", (), np.int64), ("last_ref", (), np.float64),
              ("extruding", (), np.bool_))


@njit("boolean[:](float64[:], float64[:], float64[:], float64, float64[:], float64[:])", cache=True, nogil=True)
def tanks_due(used, mass, last, fraction, time, next_update):  # noqa: ANN001, ANN201
    """Per lane: it used material (``used != 0``, NaN too) and its tank changed by more than ``fraction``
    of its ``last`` mass (``tank_masses``' test) or its controller's mass model is due at ``time``."""
    out = np.empty(used.shape[0], np.bool_)
    for i in range(used.shape[0]):
        refresh = abs(mass[i] - last[i]) - fraction * last[i] > 0
        out[i] = used[i] != 0 and (refresh or time[i] >= next_update[i] - 1e-12)
    return out


@njit("void(int64[:], float64[:, :], float64[:, :], float64[:, :, :], float64[:], float64[:], float64, float64,"
      " float64[:, :], float64[:], float64[:, :])", cache=True, nogil=True)
def lanes_gust_step(lanes, shared, own, z, a, b, c_shared, c_own, mean, std, out):  # noqa: ANN001, ANN201
    """Each listed lane's :meth:`Wind.step <aerial_print_env.sim.disturbances.Wind.step>` of one UAV:
    its own :func:`~aerial_print_env.sim.disturbances.gust_step` on its row of the OU states (N, 3),
    normals ``z`` (N, 2, 3), factors ``a``, ``b`` (N,) and mean wind (N, 3), its gusty wind into ``out``."""
    for i in lanes:
        gust_step(shared[i], own[i:i + 1], z[i], a[i], b[i], c_shared, c_own, mean[i], std, out[i:i + 1])


@njit("Tuple((float64[:, :], float64[:], float64[:], int64[:], float64[:], int64[:], int64[:]))(float64[:, :, :],"
      " float64[:, :], int64[:, :], float64[:, :], float64[:], float64, float64, float64[:], float64[:],"
      " float64[:, :], float64[:], int64[:], float64[:], boolean[:])", cache=True, nogil=True)
def lay_lanes(positions, extruded, chunk, ref, t0, dt, spacing, arc, pending, last_pos, last_time,  # noqa: ANN001, ANN201
              last_chunk, last_ref, extruding):  # noqa: ANN001
    """Each lane's :meth:`Deposition.deposit <aerial_print_env.sim.deposition.Deposition.deposit>` of
    one UAV (K+1, N, 3 nozzles; K, N volumes, chunks, refs; ``t0`` (N,) each lane's time): its own
    :func:`~aerial_print_env.sim.deposition.lay_beads` call when material flows, the pending flush of
    a stopped extruder when none does; the per-lane state (N,) updated in place. Returns the beads
    (centre, volume, time, chunk, ref, and the lane that laid each; lane by lane) and the count per
    lane after a leading status (-1: a volume below 0 or not finite)."""
    k, n = extruded.shape
    parts = []
    counts = np.zeros(n + 1, np.int64)
    for i in range(n):
        col = extruded[:, i:i + 1]
        flow = extrusion_state(col)
        if flow < 0:
            counts[0] = -1
            break
        if flow == 0:  # Deposition._flush_stopped: the material still pending, where extrusion ended
            if pending[i] > 0:
                c = np.empty((1, 3))
                c[0] = last_pos[i]
                parts.append((c, np.array([pending[i]]), np.array([last_time[i]]), np.array([last_chunk[i]]),
                              np.array([last_ref[i]])))
                pending[i] = 0.0
                counts[i + 1] = 1
            extruding[i] = False
            continue
        (centre, vol, when, bead_chunk, _, bead_ref, new_arc, new_pending, lp, lt, lc, lr, ext) = lay_beads(
            positions[:, i:i + 1], col, chunk[:, i:i + 1], ref[:, i:i + 1], t0[i], dt, spacing, arc[i:i + 1],
            pending[i:i + 1], last_pos[i:i + 1], last_time[i:i + 1], last_chunk[i:i + 1], last_ref[i:i + 1])
        arc[i], pending[i], last_time[i], last_chunk[i], last_ref[i], extruding[i] = new_arc[0], new_pending[0], \
            lt[0], lc[0], lr[0], ext[0]
        last_pos[i] = lp[0]
        if len(vol):
            parts.append((centre, vol, when, bead_chunk, bead_ref))
            counts[i + 1] = len(vol)
    total = 0
    for p in parts:
        total += len(p[1])
    centre = np.empty((total, 3))
    volume, when, bead_chunk, bead_ref = np.empty(total), np.empty(total), np.empty(total, np.int64), np.empty(total)
    m = 0
    for p in parts:
        c = len(p[1])
        centre[m:m + c] = p[0]
        volume[m:m + c], when[m:m + c], bead_chunk[m:m + c], bead_ref[m:m + c] = p[1], p[2], p[3], p[4]
        m += c
    lane = np.empty(total, np.int64)
    m = 0
    for i in range(n):  # the parts came lane by lane
        lane[m:m + counts[i + 1]] = i
        m += counts[i + 1]
    return centre, volume, when, bead_chunk, bead_ref, lane, counts
