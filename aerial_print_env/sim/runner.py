"""Fly one toolpath with one UAV in MuJoCo, the SE(3) controller in the loop, and score it.

``fly_toolpath(toolpath, fleet, flight, arm_mode=..., speed=...) -> TrackResult``: builds the
nozzle reference and the body reference (arm inversion), a one-UAV model from
:func:`aerial_print_env.sim.mjcf.fleet_mjcf`, and runs the loop at the controller rate: read the
state from ``qpos``/``qvel`` (the quaternion through ``mju_quat2Mat``; ``xmat`` after
``mj_step`` is one physics step stale), compute rotor thrusts, set ``ctrl``, then
``mj_step(model, data, nstep=physics/controller)``. Per step only the state is copied out; the
nozzle positions come after the loop from the recorded body poses and arm angles through
:func:`aerial_print_env.flight.kinematics.forward` (vectorised), so Python work per physics step
is nil. The tank empties by the reference's flow rate; the tank body and the controller's mass
model follow it by the fleet simulator's own rule (:class:`~aerial_print_env.sim.payload.PayloadFollower`).

Timing: ``wall_seconds`` is the loop's wall-clock time and ``realtime_factor`` = simulated /
wall seconds; ``cpu_seconds`` (process time) gives ``realtime_factor_cpu``, less disturbed when
other work shares the cores.

Errors are the distance between the measured and the desired nozzle position, scored over the
samples where the reference extrudes: RMS, 95th percentile, largest (mm); and the tool-axis
error, the angle between the flown tool axis (body attitude and true joint angle) and the planned
one (the G-code move's, else the reference's), RMS and largest (degrees).

With an actuated arm whose reference follows the tool axis (``body_ref.follows_axis``) the
servo's command is the reference's joint angle with its feed-forward
(:func:`aerial_print_env.flight.arm.servo_command`), written into ``ctrl`` every controller tick,
and the controller's centre-of-mass moment follows the reference's joint angle; the arm starts
on the reference's angle. Otherwise the servo holds the configured tilt, as before.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from ..config.fleet import FleetConfig
from ..config.flight import FlightConfig
from ..slicing.toolpath import Toolpath
from ..flight.controller import ControlInputError, SE3Controller
from ..flight.arm import axis_angle_deg
from ..flight.kinematics import arm_vector, forward
from ..flight.params import GRAVITY, VehicleParams
from ..flight.state import FleetState
from ..flight.trajectory import Reference, body_reference_from, nozzle_reference


@dataclass(frozen=True, eq=False)
class TrackResult:
    """Recorded flight: times ``t`` (K,), ``desired``/``measured`` nozzle (K, 3), ``extruding``
    (K,), ``error`` (K,) m, ``body`` (K, 3), ``axis_error`` (K,) degrees between the flown and the
    planned tool axis, and the scores."""

    t: np.ndarray
    desired: np.ndarray
    measured: np.ndarray
    extruding: np.ndarray
    error: np.ndarray
    body: np.ndarray
    layer: np.ndarray
    rms_mm: float
    p95_mm: float
    max_mm: float
    sim_seconds: float
    wall_seconds: float
    setup_seconds: float
    reference_deviation_mm: float
    saturated_fraction: float
    material_used_m3: float
    tank_mass_start: float
    tank_mass_end: float
    arm_mode: str
    speed: float | None
    failure: str = ""
    arm_angle: np.ndarray | None = None
    extra: dict = field(default_factory=dict)
    axis_error: np.ndarray | None = None
    axis_rms_deg: float = 0.0
    axis_max_deg: float = 0.0

    @property
    def realtime_factor(self) -> float:
        return self.sim_seconds / self.wall_seconds if self.wall_seconds > 0 else math.inf

    def summary(self) -> dict:
        """The figures written to ``track.json``."""
        return {
            "rms_mm": self.rms_mm, "p95_mm": self.p95_mm, "max_mm": self.max_mm,
            "sim_seconds": self.sim_seconds, "wall_seconds": self.wall_seconds,
            "realtime_factor": self.realtime_factor, "setup_seconds": self.setup_seconds,
            "reference_deviation_mm": self.reference_deviation_mm,
            "saturated_fraction": self.saturated_fraction,
            "material_used_m3": self.material_used_m3, "tank_mass_start_kg": self.tank_mass_start,
            "tank_mass_end_kg": self.tank_mass_end, "arm_mode": self.arm_mode, "speed": self.speed,
            "axis_rms_deg": self.axis_rms_deg, "axis_max_deg": self.axis_max_deg,
            "failure": self.failure, **self.extra,
        }


def nozzle_errors(error: np.ndarray, extruding: np.ndarray) -> tuple[float, float, float]:
    """RMS, 95th percentile and largest error (mm) over the extruding samples."""
    e = error[extruding]
    if len(e) == 0:
        return 0.0, 0.0, 0.0
    return (float(np.sqrt(np.mean(e ** 2)) * 1e3), float(np.percentile(e, 95) * 1e3), float(e.max() * 1e3))


def fly_toolpath(toolpath: Toolpath, fleet: FleetConfig, flight: FlightConfig | None = None, *,
                 arm_mode: str | None = None, speed: float | None = None,
                 pad: tuple[float, float, float] = (0.0, 0.0, 0.0), inversion: str = "stable",
                 travel_speed: float = 0.3, progress: bool = False, chunk: int | None = None) -> TrackResult:
    """Fly ``toolpath`` from ``pad`` and back with one UAV; see the module docstring (``chunk``
    names the chunk in errors)."""
    flight = flight or FlightConfig()
    t_setup = time.perf_counter()
    if arm_mode is not None and arm_mode != fleet.arm.mode:  # the reference follows the tool axis when actuated
        fleet = replace(fleet, arm=replace(fleet.arm, mode=arm_mode))
    nozzle = nozzle_reference(toolpath, fleet, flight, pad=pad, speed=speed, travel_speed=travel_speed,
                              chunk=chunk)
    body_ref = body_reference_from(nozzle, fleet, flight, inversion=inversion)
    setup = time.perf_counter() - t_setup
    res = simulate(body_ref, fleet, flight, arm_mode=arm_mode, pad=pad, nozzle_ref=nozzle, toolpath=toolpath,
                   progress=progress)
    return replace(res, setup_seconds=res.setup_seconds + setup, speed=speed,
                   extra={**res.extra, "inversion": inversion})


def simulate(body_ref: Reference, fleet: FleetConfig, flight: FlightConfig | None = None, *,
             arm_mode: str | None = None, pad: tuple[float, float, float] = (0.0, 0.0, 0.0),
             nozzle_ref: Reference | None = None, toolpath: Toolpath | None = None, arm_angle0: float | None = None,
             progress: bool = False) -> TrackResult:
    """Track a body reference in MuJoCo (one UAV on ``pad``). The desired nozzle is
    ``nozzle_ref``, or, without one, the body reference plus the arm hanging from a level body.
    ``arm_angle0`` starts a jointed arm away from its tilt (to make it swing). Ctrl-C stops the
    flight and returns what was flown (``failure == "interrupted"``)."""
    from tqdm import tqdm

    from .mjcf import FleetIndex, TankMass, fleet_mjcf
    from .payload import PayloadFollower

    flight = flight or FlightConfig()
    t_setup = time.perf_counter()
    mode = fleet.arm.mode if arm_mode is None else arm_mode
    nsub = max(1, int(round(flight.physics_rate_hz / flight.controller_rate_hz)))
    model = mujoco.MjModel.from_xml_string(
        fleet_mjcf(fleet, n_uavs=1, pads=[pad], physics_rate_hz=flight.physics_rate_hz, arm_mode=mode))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    idx = FleetIndex.from_model(model, 1)
    tank = TankMass(model, idx, fleet)
    dt_c = model.opt.timestep * nsub
    steps = int(math.floor(body_ref.duration / dt_c))
    tk = body_ref.t[0] + np.arange(steps + 1) * dt_c
    bs = body_ref.sample(tk)
    arm = fleet.arm
    if nozzle_ref is not None:
        ns = nozzle_ref.sample(tk)
        des_all = ns.position
    else:
        ns = bs
        des_all = bs.position + arm_vector(arm.tilt, arm.length_to_joint, arm.length_to_nozzle)
    capacity = tank.capacity.copy()
    material = capacity.copy()
    params = VehicleParams.from_fleet(fleet, material_m3=material, n=1)
    ctrl = SE3Controller(params, flight, dt=dt_c)
    payload = PayloadFollower(tank, fleet, ctrl, t0=float(tk[0]))

    q0, v0 = idx.qpos[0, 0], idx.qvel[0, 0]
    arm_adr = int(idx.arm_qpos[0])
    data.qpos[q0:q0 + 3] = bs.position[0]
    data.qpos[q0 + 3:q0 + 7] = (1.0, 0.0, 0.0, 0.0)
    if arm_adr >= 0 and arm_angle0 is not None:
        data.qpos[arm_adr] = arm_angle0
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    pos = data.qpos[q0:q0 + 3].reshape(1, 3)
    quat = data.qpos[q0 + 3:q0 + 7]
    vel = data.qvel[v0:v0 + 3].reshape(1, 3)
    omg = data.qvel[v0 + 3:v0 + 6].reshape(1, 3)
    rot9 = np.zeros(9)
    state = FleetState(pos, vel, rot9.reshape(1, 3, 3), omg)
    ctrl_idx = idx.ctrl[0]
    follow = body_ref.follows_axis and mode == "actuated" and int(idx.arm_ctrl[0]) >= 0
    if follow:  # the servo tracks the reference's joint angle; the controller's CoM moment follows it
        from ..flight.arm import arm_gravity_moment, servo_command

        g_spec = np.linalg.norm(bs.acceleration + np.array([0.0, 0.0, GRAVITY]), axis=1)
        servo = servo_command(bs.arm_angle, bs.arm_rate, bs.arm_acceleration, g_spec, arm)
        mgc = arm_gravity_moment(bs.arm_angle, arm)[:, None, :]
        arm_ctrl = int(idx.arm_ctrl[0])
        data.qpos[arm_adr] = bs.arm_angle[0]
        data.ctrl[arm_ctrl] = servo[0]
        mujoco.mj_forward(model, data)
    rec_q = np.zeros((steps + 1, 7))
    rec_arm = np.full(steps + 1, arm.tilt)
    rec_q[0] = data.qpos[q0:q0 + 7]
    if arm_adr >= 0:
        rec_arm[0] = data.qpos[arm_adr]
    used_per_step = ns.flow * dt_c
    saturated = 0
    failure = ""
    tank_start = float(tank.mass(material)[0])
    setup = time.perf_counter() - t_setup
    t0 = time.perf_counter()
    c0 = time.process_time()
    k = 0
    bar = tqdm(total=round(steps * dt_c), unit="sim s", desc="flying", disable=not progress, leave=False)
    tick = max(1, int(round(1.0 / dt_c)))
    try:
        for k in range(steps):
            if k % tick == 0 and k:
                bar.update(1)
            mujoco.mju_quat2Mat(rot9, quat)
            if follow:
                ctrl.set_arm_moment(mgc[k])
                data.ctrl[arm_ctrl] = servo[k]
            thrusts, info = ctrl.compute(state, bs.flat(slice(k, k + 1)))
            saturated += int(info.saturated[0])
            data.ctrl[ctrl_idx] = thrusts[0]
            mujoco.mj_step(model, data, nstep=nsub)
            rec_q[k + 1] = data.qpos[q0:q0 + 7]
            if arm_adr >= 0:
                rec_arm[k + 1] = data.qpos[arm_adr]
            if used_per_step[k] > 0:
                np.maximum(material - used_per_step[k], 0.0, out=material)
                payload.update(material, float(tk[k + 1]))
        k = steps
    except ControlInputError as exc:
        failure = f"controller stopped at t = {tk[k]:.3f} s: {exc}"
    except KeyboardInterrupt:
        failure = "interrupted"
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    bar.close()
    n_done = k
    np.maximum(material, 0.0, out=material)
    tank.set(material)
    rmat = np.zeros((n_done + 1, 9))
    for i in range(n_done + 1):  # post-processing, outside the timed loop
        mujoco.mju_quat2Mat(rmat[i], rec_q[i, 3:7])
    meas, axis = forward(rec_q[: n_done + 1, :3], rmat.reshape(-1, 3, 3), rec_arm[: n_done + 1],
                         arm.length_to_joint, arm.length_to_nozzle)
    des = des_all[: n_done + 1]
    ext = ns.extruding[: n_done + 1]
    seg = ns.segment[: n_done + 1]
    planned = np.tile([0.0, 0.0, 1.0], (n_done + 1, 1)) if ns.tool_axis is None else ns.tool_axis[: n_done + 1]
    if toolpath is not None and len(toolpath):
        planned = np.where((seg >= 0)[:, None], toolpath.tool_axis[np.clip(seg, 0, len(toolpath) - 1)], planned)
    axis_err = axis_angle_deg(axis, planned / np.linalg.norm(planned, axis=1, keepdims=True))
    ax_e = axis_err[ext & np.isfinite(axis_err)]
    axis_rms = float(np.sqrt(np.mean(ax_e ** 2))) if len(ax_e) else 0.0
    axis_max = float(ax_e.max()) if len(ax_e) else 0.0
    err = np.linalg.norm(meas - des, axis=1)
    if not np.all(np.isfinite(err)):
        failure = failure or "the simulation produced a non-finite state"
        err = np.where(np.isfinite(err), err, np.inf)
    rms, p95, mx = nozzle_errors(err, ext)
    if toolpath is not None and len(toolpath):
        layer = np.where(seg >= 0, toolpath.layer[np.clip(seg, 0, len(toolpath) - 1)], -1)
    else:
        layer = np.full(n_done + 1, -1)
    return TrackResult(
        t=tk[: n_done + 1], desired=des, measured=meas, extruding=ext, error=err,
        body=rec_q[: n_done + 1, :3].copy(), layer=layer, rms_mm=rms, p95_mm=p95, max_mm=mx,
        sim_seconds=float(n_done * dt_c), wall_seconds=wall, setup_seconds=setup,
        reference_deviation_mm=(nozzle_ref.max_deviation if nozzle_ref is not None else 0.0) * 1e3,
        saturated_fraction=saturated / max(n_done, 1),
        material_used_m3=float(capacity[0] - material[0]), tank_mass_start=tank_start,
        tank_mass_end=float(model.body_mass[idx.tank_body[0]]), arm_mode=mode, speed=None,
        failure=failure, arm_angle=rec_arm[: n_done + 1].copy(),
        extra={"controller_rate_hz": 1.0 / dt_c, "physics_rate_hz": 1.0 / model.opt.timestep,
               "cpu_seconds": cpu, "realtime_factor_cpu": float(n_done * dt_c) / cpu if cpu > 0 else math.inf},
        axis_error=axis_err, axis_rms_deg=axis_rms, axis_max_deg=axis_max)
