"""Toolpath -> timed nozzle reference, then the body reference that puts the nozzle there.

How the reference is built (all vectorised except two short passes over the segments):

1. Path: take-off point above the home pad -> climb to a safe height -> over the first point ->
   down to it -> the toolpath's segments in order (travel moves at travel speed with the
   extrusion off) -> up to the safe height -> over the pad -> down. Zero-length moves are dropped.
2. Junction speeds (the classic planner): a corner of turn angle alpha between two moves may be
   passed at speed v_j with velocity jump 2 v_j sin(alpha / 2) <= min(8 delta / T_s, a T_1),
   where delta is ``junction_deviation``, T_s the smoothing time of step 4 and T_1 its widest
   window (the smoothed path then misses the corner point by at most delta, see below, and
   the smoothed jump adds at most the move's acceleration limit a); the speed is zero where the extrusion switches
   on or off, at the ends, and wherever forward/backward passes with the acceleration limit
   (``print_acceleration`` while extruding, ``max_acceleration`` for travel) require it.
3. Per move a trapezoidal speed profile (accelerate, cruise, decelerate) sampled on a uniform
   grid at ``reference_rate_hz``: continuous speed, but the velocity *direction* jumps at corners.
4. Smoothing: a cascade of four centred moving averages (widths 0.4, 0.3, 0.2, 0.1 of T_s) over
   the sampled positions. A symmetric kernel k turns a velocity jump dv at a corner into a
   rounded corner missing the corner point by |dv| E|tau| / 2 <= |dv| T_s / 8, which is what the
   junction limit of step 2 bounds; on straight runs it changes nothing. The result has
   continuous velocity, acceleration and jerk and bounded snap, as the controller's flatness
   feed-forward needs. Being centred, it adds no delay: the extrusion flag and flow stay aligned.
5. Derivatives v, a, j, s by central differences of the smooth positions; the flow rate is the
   move's material per metre times the smoothed speed.

The largest distance of the extruding reference from the extrusion polyline is measured, not
assumed, and reported as ``Reference.max_deviation``. With a rigid or passive arm the yaw is held
at ``flight.yaw`` and the arm at its configured tilt. With ``fleet.arm.mode: actuated`` the arm
follows the toolpath's per-move tool axis (:mod:`aerial_print_env.flight.arm`): the nozzle
reference carries the nominal yaw and joint angle of every sample (``yaw``, ``arm_angle``, with
rates and accelerations, smooth transitions between moves, the rest pose ``flight.yaw``/``arm.tilt``
at both ends, the hold at each end lengthened to fit its transition) and the planned
``tool_axis``; the body reference compensates both for the body's lean
(:func:`aerial_print_env.flight.kinematics.body_reference_following`).

API: ``nozzle_reference(toolpath, fleet, flight, pad, speed=None) -> Reference`` and
``body_reference_from(nozzle_ref, fleet, flight) -> Reference`` (with ``omega_d``/``domega_d``
precomputed); ``Reference.sample(t)`` interpolates every field at many times at once and
``Reference.flat(rows)`` gives the controller's :class:`FlatReference`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np
from scipy.ndimage import uniform_filter1d

from ..config.fleet import ArmConfig, FleetConfig
from ..config.flight import FlightConfig
from ..slicing.toolpath import Toolpath
from .kinematics import body_reference, body_reference_following, derivatives
from .state import FlatReference

SMOOTHING_SPLIT = (0.4, 0.3, 0.2, 0.1)
TAKEOFF_CLEARANCE = 0.10  # nozzle height above the pad at take-off and landing, m
FEEDFORWARD_BLOCK = 20000  # samples per block of the vectorised flatness feed-forward


@dataclass(frozen=True, eq=False)
class Reference:
    """A timed reference on a uniform grid: ``t`` (K,), ``position`` ... ``snap`` (K, 3),
    ``yaw``, ``yaw_rate``, ``yaw_acceleration`` (K,), ``flow`` (K,) m^3/s, ``extruding`` (K,)
    bool, ``segment`` (K,) index of the toolpath move (-1: approach/departure), and for a body
    reference the attitude feed-forward ``omega_d``/``domega_d`` (K, 3). ``max_deviation`` is the
    largest distance of the extruding samples from the extrusion polyline, m. An actuated arm's
    reference adds the planned ``tool_axis`` (K, 3) and the joint's ``arm_angle``, ``arm_rate``,
    ``arm_acceleration`` (K,) rad, rad/s, rad/s^2 (None otherwise)."""

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    snap: np.ndarray
    yaw: np.ndarray
    yaw_rate: np.ndarray
    yaw_acceleration: np.ndarray
    flow: np.ndarray
    extruding: np.ndarray
    segment: np.ndarray
    omega_d: np.ndarray | None = None
    domega_d: np.ndarray | None = None
    max_deviation: float = 0.0
    tool_axis: np.ndarray | None = None
    arm_angle: np.ndarray | None = None
    arm_rate: np.ndarray | None = None
    arm_acceleration: np.ndarray | None = None

    @property
    def follows_axis(self) -> bool:
        """Whether the arm's joint follows the tool axis (an actuated arm's reference)."""
        return self.arm_angle is not None

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    def sample(self, t: np.ndarray | float) -> "Reference":
        """Every field at times ``t`` (linear interpolation; the extrusion flag and segment of
        the nearest grid sample; clamped to the ends)."""
        tq = np.atleast_1d(np.asarray(t, float))
        if not np.all(np.isfinite(tq)):
            raise ValueError("reference.sample got a non-finite time")
        x = (np.clip(tq, self.t[0], self.t[-1]) - self.t[0]) / self.dt
        i0 = np.minimum(np.floor(x).astype(int), len(self.t) - 2)
        w = (x - i0)[:, None]
        nearest = np.minimum(np.round(x).astype(int), len(self.t) - 1)
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "max_deviation" or v is None:
                out[f.name] = v
            elif f.name in ("extruding", "segment"):
                out[f.name] = v[nearest]
            elif v.ndim == 1:
                out[f.name] = v[i0] * (1 - w[:, 0]) + v[i0 + 1] * w[:, 0]
            else:
                out[f.name] = v[i0] * (1 - w) + v[i0 + 1] * w
        out["t"] = tq
        return Reference(**out)

    def flat(self, rows: slice | np.ndarray) -> FlatReference:
        """The controller's reference for the given rows (one row per UAV)."""
        return FlatReference(self.position[rows], self.velocity[rows], self.acceleration[rows],
                             self.jerk[rows], self.snap[rows], self.yaw[rows], self.yaw_rate[rows],
                             self.yaw_acceleration[rows],
                             None if self.omega_d is None else self.omega_d[rows],
                             None if self.domega_d is None else self.domega_d[rows])


@dataclass(frozen=True, eq=False)
class _Moves:
    start: np.ndarray
    end: np.ndarray
    speed: np.ndarray
    accel: np.ndarray
    extruding: np.ndarray
    volume: np.ndarray
    segment: np.ndarray


def _moves(toolpath: Toolpath, pad: np.ndarray, flight: FlightConfig, speed: float | None,
           travel_speed: float) -> _Moves:
    """The path of step 1 as straight moves with their speed and acceleration limits."""
    if len(toolpath) == 0:
        raise ValueError("cannot build a reference from an empty toolpath")
    pad = np.asarray(pad, float)
    safe_z = max(float(toolpath.start[:, 2].max()), float(toolpath.end[:, 2].max())) + flight.approach_height
    home = pad + np.array([0.0, 0.0, TAKEOFF_CLEARANCE])
    first, last = toolpath.start[0], toolpath.end[-1]
    pre = [home, np.array([home[0], home[1], safe_z]), np.array([first[0], first[1], safe_z]), first]
    post = [last, np.array([last[0], last[1], safe_z]), np.array([home[0], home[1], safe_z]), home]
    ext = toolpath.extruding
    v_print = toolpath.feed if speed is None else np.full(len(toolpath), float(speed))
    v_travel = np.where(toolpath.feed > 0, toolpath.feed, travel_speed)  # G0 moves keep their feed
    v_tool = np.minimum(np.where(ext, v_print, v_travel), flight.max_velocity)
    if np.any(v_tool <= 0):
        raise ValueError(f"toolpath move {int(np.argmax(v_tool <= 0))} has a feed of 0 m/s")
    v_trav = min(travel_speed, flight.max_velocity)
    starts = np.vstack([np.array(pre[:-1]), toolpath.start, np.array(post[:-1])])
    ends = np.vstack([np.array(pre[1:]), toolpath.end, np.array(post[1:])])
    n_pre = len(pre) - 1
    speed_all = np.concatenate([np.full(n_pre, v_trav), v_tool, np.full(n_pre, v_trav)])
    ext_all = np.concatenate([np.zeros(n_pre, bool), ext, np.zeros(n_pre, bool)])
    vol_all = np.concatenate([np.zeros(n_pre), toolpath.volume, np.zeros(n_pre)])
    seg_all = np.concatenate([np.full(n_pre, -1), np.arange(len(toolpath)), np.full(n_pre, -1)])
    acc_all = np.where(ext_all, flight.print_acceleration, flight.max_acceleration)
    keep = np.linalg.norm(ends - starts, axis=1) > 1e-9
    if not np.any(keep & ext_all) and np.any(ext):
        raise ValueError("every extrusion move of the toolpath has zero length")
    return _Moves(starts[keep], ends[keep], speed_all[keep], acc_all[keep], ext_all[keep],
                  vol_all[keep], seg_all[keep])


def _junction_speeds(mv: _Moves, dv_max: float, t_first: float) -> np.ndarray:
    """Speeds at the n+1 move boundaries (step 2)."""
    d = mv.end - mv.start
    length = np.linalg.norm(d, axis=1)
    u = d / length[:, None]
    n = len(length)
    vj = np.zeros(n + 1)
    cosang = np.clip(np.einsum("ij,ij->i", u[:-1], u[1:]), -1.0, 1.0)
    half_sin = np.sqrt(np.maximum(0.0, (1.0 - cosang) / 2.0))  # sin(alpha / 2)
    with np.errstate(divide="ignore"):
        dv = np.minimum(dv_max, np.minimum(mv.accel[:-1], mv.accel[1:]) * t_first)
        corner = np.where(half_sin > 1e-9, dv / (2.0 * half_sin), np.inf)
    vj[1:-1] = np.minimum(np.minimum(mv.speed[:-1], mv.speed[1:]), corner)
    vj[1:-1][mv.extruding[:-1] != mv.extruding[1:]] = 0.0
    for i in range(n):  # forward pass: reachable from the previous junction
        vj[i + 1] = min(vj[i + 1], math.sqrt(vj[i] ** 2 + 2.0 * mv.accel[i] * length[i]))
    for i in range(n - 1, -1, -1):  # backward pass: able to slow down for the next one
        vj[i] = min(vj[i], math.sqrt(vj[i + 1] ** 2 + 2.0 * mv.accel[i] * length[i]))
    return vj


def _trapezoids(mv: _Moves, vj: np.ndarray) -> tuple[np.ndarray, ...]:
    """Each move's peak speed and its times accelerating, cruising and slowing down (step 3)."""
    length = np.linalg.norm(mv.end - mv.start, axis=1)
    a, v0, v1 = mv.accel, vj[:-1], vj[1:]
    vp = np.minimum(mv.speed, np.sqrt(np.maximum((2 * a * length + v0 ** 2 + v1 ** 2) / 2, 0.0)))
    vp = np.maximum(vp, np.maximum(v0, v1))
    d_acc = (vp ** 2 - v0 ** 2) / (2 * a)
    d_dec = (vp ** 2 - v1 ** 2) / (2 * a)
    d_cru = np.maximum(length - d_acc - d_dec, 0.0)
    t_acc, t_dec = (vp - v0) / a, (vp - v1) / a
    t_cru = d_cru / np.maximum(vp, 1e-12)
    return vp, t_acc, t_cru, t_dec


def _grid(t_end: float, dt: float) -> np.ndarray:
    return np.arange(0.0, t_end + dt, dt)


def _sample_trapezoids(mv: _Moves, vj: np.ndarray, dt: float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Grid times, raw positions (K, 3), move index (K,) and raw speeds (K,) of step 3."""
    d = mv.end - mv.start
    length = np.linalg.norm(d, axis=1)
    u = d / length[:, None]
    a, v0 = mv.accel, vj[:-1]
    vp, t_acc, t_cru, t_dec = _trapezoids(mv, vj)
    dur = t_acc + t_cru + t_dec
    t_start = np.concatenate([[0.0], np.cumsum(dur)])
    t = _grid(t_start[-1], dt)
    k = np.clip(np.searchsorted(t_start, t, side="right") - 1, 0, len(dur) - 1)
    tau = np.clip(t - t_start[k], 0.0, dur[k])
    ta, tc = t_acc[k], t_cru[k]
    ph1 = np.minimum(tau, ta)
    ph2 = np.clip(tau - ta, 0.0, tc)
    ph3 = np.clip(tau - ta - tc, 0.0, t_dec[k])
    s = v0[k] * ph1 + 0.5 * a[k] * ph1 ** 2 + vp[k] * ph2 + vp[k] * ph3 - 0.5 * a[k] * ph3 ** 2
    s = np.minimum(s, length[k])
    speed = np.where(tau < ta, v0[k] + a[k] * tau, np.where(tau < ta + tc, vp[k], vp[k] - a[k] * ph3))
    return t, mv.start[k] + u[k] * s[:, None], k, speed


def _smooth(x: np.ndarray, dt: float, total: float) -> np.ndarray:
    """Cascade of centred moving averages (step 4), the ends held (the path starts and ends at rest)."""
    for share in SMOOTHING_SPLIT:
        w = int(round(share * total / dt)) | 1  # odd, so the filter is centred
        if w > 1:
            x = uniform_filter1d(x, size=w, axis=0, mode="nearest")
    return x


def _polyline_deviation(p: np.ndarray, k: np.ndarray, mv: _Moves, window: int = 3) -> np.ndarray:
    """Distance of each sample to the nearest extrusion move within +-window moves of its own."""
    starts, ends = mv.start, mv.end
    best = np.full(len(p), np.inf)
    for off in range(-window, window + 1):
        j = np.clip(k + off, 0, len(starts) - 1)
        ok = mv.extruding[j]
        a, b = starts[j], ends[j]
        ab = b - a
        s = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
        dist = np.linalg.norm(p - (a + ab * s[:, None]), axis=1)
        best = np.where(ok, np.minimum(best, dist), best)
    return best


def _arm_targets(toolpath: Toolpath, mv: _Moves, fleet: FleetConfig, flight: FlightConfig,
                 chunk: int | None) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Nominal yaw and joint angle per kept move (approach and departure: the first and last
    toolpath move's), and the start and end transitions' durations from and to the rest pose."""
    from .arm import move_targets, transition_time

    arm = fleet.arm
    yaw_tp, th_tp = move_targets(toolpath.tool_axis, flight.yaw, arm.tilt, arm, flight, chunk)
    seg = mv.segment
    first = int(np.argmax(seg >= 0)) if np.any(seg >= 0) else len(seg)
    idx = np.where(seg >= 0, seg, np.where(np.arange(len(seg)) < first, 0, len(toolpath) - 1))
    yaw, th = yaw_tp[idx], th_tp[idx]
    t_in = transition_time(yaw[0] - flight.yaw, th[0] - arm.tilt, arm, flight)
    end_yaw = flight.yaw + float(np.round((yaw[-1] - flight.yaw) / (2 * np.pi))) * 2 * np.pi
    t_out = transition_time(end_yaw - yaw[-1], arm.tilt - th[-1], arm, flight)
    return yaw, th, t_in, t_out


def _insert_dwells(p_raw: np.ndarray, k: np.ndarray, mv: _Moves, yaw_m: np.ndarray, th_m: np.ndarray,
                   fleet: FleetConfig, flight: FlightConfig, dt: float, ts: float
                   ) -> tuple[np.ndarray, np.ndarray, list[tuple[int, float, float, float]]]:
    """Where the nominal pair changes between two moves: a dwell at rest (extrusion off) for the
    transition where the extrusion switches there (the path is at rest at that junction), else a
    transition centred on the junction. Returns the raw positions and move indices with the dwells
    inserted, and the interior transitions as (sample index, offset s, d_yaw, d_theta): each
    starts ``offset`` seconds after that (unpadded) sample."""
    from .arm import transition_time

    change = np.flatnonzero((yaw_m[1:] != yaw_m[:-1]) | (th_m[1:] != th_m[:-1]))
    steps: list[tuple[int, float, float, float]] = []
    if not len(change):
        return p_raw, k, steps
    arm = fleet.arm
    first_at = np.searchsorted(k, np.arange(len(yaw_m)))  # first grid sample of each move
    pieces_p, pieces_k, at, shift = [], [], 0, 0
    for j in change:
        dy, dth = float(yaw_m[j + 1] - yaw_m[j]), float(th_m[j + 1] - th_m[j])
        d = transition_time(dy, dth, arm, flight)
        b = int(first_at[j + 1])
        if mv.extruding[j] != mv.extruding[j + 1]:  # at rest here: dwell, the extruder off
            n = int(math.ceil((d + ts) / dt)) + 1
            pieces_p += [p_raw[at:b], np.repeat(mv.start[j + 1][None], n, 0)]
            pieces_k += [k[at:b], np.full(n, j if not mv.extruding[j] else j + 1)]
            steps.append((b + shift, 0.5 * ts, dy, dth))
            at, shift = b, shift + n
        else:  # between two extruding (or two travel) moves: centred on the junction
            steps.append((b + shift, -0.5 * d, dy, dth))
    pieces_p.append(p_raw[at:])
    pieces_k.append(k[at:])
    return np.concatenate(pieces_p), np.concatenate(pieces_k), steps


def _arm_profile(t: np.ndarray, yaw_m: np.ndarray, th_m: np.ndarray, interior: list[tuple[int, float, float, float]],
                 fleet: FleetConfig, flight: FlightConfig, pad_n: int, path_end: float, ts: float
                 ) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """Yaw and joint angle with their rates and accelerations on the grid: the rest pose, smooth
    steps to the first move's nominal pair and at each change (``interior``, from
    :func:`_insert_dwells`), back to the rest pose (step 2 of :mod:`aerial_print_env.flight.arm`)."""
    from .arm import transition_profile, transition_time

    arm = fleet.arm
    dt = float(t[1] - t[0])
    path_start = pad_n * dt
    dur = transition_time(yaw_m[0] - flight.yaw, th_m[0] - arm.tilt, arm, flight)
    t0 = path_start - ts - dur  # at rest before the smoothed path starts to move
    steps_y, steps_t = [(t0, dur, float(yaw_m[0] - flight.yaw))], [(t0, dur, float(th_m[0] - arm.tilt))]
    for b, offset, dy, dth in interior:
        d = transition_time(dy, dth, arm, flight)
        start = (pad_n + b) * dt + offset
        steps_y.append((start, d, dy))
        steps_t.append((start, d, dth))
    end_yaw = flight.yaw + float(np.round((yaw_m[-1] - flight.yaw) / (2 * np.pi))) * 2 * np.pi
    dur = transition_time(end_yaw - yaw_m[-1], arm.tilt - th_m[-1], arm, flight)
    steps_y.append((path_end + ts, dur, float(end_yaw - yaw_m[-1])))
    steps_t.append((path_end + ts, dur, float(arm.tilt - th_m[-1])))
    return transition_profile(t, flight.yaw, steps_y), transition_profile(t, arm.tilt, steps_t)


def _timed_moves(toolpath: Toolpath, pad: np.ndarray | tuple[float, float, float], flight: FlightConfig,
                 speed: float | None, travel_speed: float) -> tuple[_Moves, np.ndarray]:
    """Steps 1 and 2: the moves and the speeds at their junctions."""
    mv = _moves(toolpath, np.asarray(pad, float), flight, speed, travel_speed)
    ts = flight.smoothing_time
    dv_max = 8.0 * flight.junction_deviation / ts if ts > 0 else 0.0
    return mv, _junction_speeds(mv, dv_max, SMOOTHING_SPLIT[0] * ts)


def nozzle_reference_duration(toolpath: Toolpath, fleet: FleetConfig, flight: FlightConfig,
                              pad: np.ndarray | tuple[float, float, float] = (0.0, 0.0, 0.0),
                              speed: float | None = None, travel_speed: float = 0.3, hold: float = 1.0,
                              chunk: int | None = None) -> float:
    """The duration (s) of :func:`nozzle_reference` for the same arguments, without sampling it:
    milliseconds instead of a second for a large chunk, so that a plan's time limits need no track
    (an actuated arm's dwells need the reference itself: it is built then)."""
    if fleet.arm.mode == "actuated":
        return nozzle_reference(toolpath, fleet, flight, pad, speed, travel_speed, hold, chunk).duration
    if speed is not None and not (math.isfinite(speed) and speed > 0):
        raise ValueError(f"print speed must be a positive number of m/s, got {speed!r}")
    dt = 1.0 / flight.reference_rate_hz
    mv, vj = _timed_moves(toolpath, pad, flight, speed, travel_speed)
    _, t_acc, t_cru, t_dec = _trapezoids(mv, vj)
    n_path = len(_grid(np.concatenate([[0.0], np.cumsum(t_acc + t_cru + t_dec)])[-1], dt))
    pad_n = int(math.ceil((hold + flight.smoothing_time) / dt))
    return float((np.arange(pad_n + n_path + pad_n) * dt)[-1])


def nozzle_reference(toolpath: Toolpath, fleet: FleetConfig, flight: FlightConfig,
                     pad: np.ndarray | tuple[float, float, float] = (0.0, 0.0, 0.0),
                     speed: float | None = None, travel_speed: float = 0.3, hold: float = 1.0,
                     chunk: int | None = None) -> Reference:
    """The timed nozzle reference for flying ``toolpath`` from and back to ``pad``.

    ``speed`` overrides the toolpath's print feed (m/s); travel moves keep their own feed and the
    approach and departure fly at ``travel_speed``; all capped at ``flight.max_velocity``.
    ``hold`` seconds of hover are added at both ends so the controller starts and ends in
    equilibrium. ``fleet`` matters only with an actuated arm (``fleet.arm.mode``), whose yaw and
    joint angle follow the toolpath's tool axis; ``chunk`` names the chunk in the error raised
    for a tool axis beyond the joint's range."""
    if speed is not None and not (math.isfinite(speed) and speed > 0):
        raise ValueError(f"print speed must be a positive number of m/s, got {speed!r}")
    dt = 1.0 / flight.reference_rate_hz
    mv, vj = _timed_moves(toolpath, pad, flight, speed, travel_speed)
    ts = flight.smoothing_time
    t, p_raw, k, _ = _sample_trapezoids(mv, vj, dt)
    follow = fleet.arm.mode == "actuated"
    pad_n = pad_e = int(math.ceil((hold + ts) / dt))
    if follow:
        yaw_m, th_m, t_in, t_out = _arm_targets(toolpath, mv, fleet, flight, chunk)
        p_raw, k, interior = _insert_dwells(p_raw, k, mv, yaw_m, th_m, fleet, flight, dt, ts)
        pad_n = int(math.ceil((hold + ts + t_in) / dt))
        pad_e = int(math.ceil((hold + ts + t_out) / dt))
    n_path = len(p_raw)
    p_raw = np.concatenate([np.repeat(p_raw[:1], pad_n, 0), p_raw, np.repeat(p_raw[-1:], pad_e, 0)])
    k = np.concatenate([np.full(pad_n, k[0]), k, np.full(pad_e, k[-1])])
    t = np.arange(len(p_raw)) * dt
    pos = _smooth(p_raw, dt, ts)
    vel, acc, jerk, snap = derivatives(pos, dt, 4)
    ext = mv.extruding[k].copy()
    ext[:pad_n] = ext[-pad_e:] = False
    seg_len = np.linalg.norm(mv.end - mv.start, axis=1)
    flow = np.where(ext, mv.volume[k] / seg_len[k] * np.linalg.norm(vel, axis=1), 0.0)
    dev = _polyline_deviation(pos[ext], k[ext], mv) if np.any(ext) else np.zeros(0)
    zeros = np.zeros(len(t))
    ref = Reference(t, pos, vel, acc, jerk, snap, np.full(len(t), flight.yaw), zeros, zeros.copy(),
                    flow, ext, mv.segment[k], max_deviation=float(dev.max()) if len(dev) else 0.0)
    if not follow:
        return ref
    from .arm import level_axis

    (yaw, yaw_r, yaw_a), (th, th_r, th_a) = _arm_profile(t, yaw_m, th_m, interior, fleet, flight, pad_n,
                                                         (pad_n + n_path - 1) * dt, ts)
    return replace(ref, yaw=yaw, yaw_rate=yaw_r, yaw_acceleration=yaw_a, tool_axis=level_axis(yaw, th),
                   arm_angle=th, arm_rate=th_r, arm_acceleration=th_a)


def _check_joint_range(theta: np.ndarray, nozzle: Reference, arm: ArmConfig) -> None:
    """Refuse a compensated joint angle beyond the hinge's range (the nominal one was checked per move)."""
    limit = min(arm.joint_range + math.radians(5.0), 0.5 * math.pi - 0.02)
    bad = np.flatnonzero(np.abs(theta) > limit)
    if len(bad):
        i = int(bad[0])
        raise ValueError(f"toolpath move {int(nozzle.segment[i])}: the joint angle compensating the body's lean"
                         f" reaches {math.degrees(theta[i]):.1f} deg at t = {nozzle.t[i]:.2f} s, beyond the hinge's"
                         f" {math.degrees(limit):.1f} deg")


def body_reference_from(nozzle: Reference, fleet: FleetConfig, flight: FlightConfig,
                        inversion: str = "stable") -> Reference:
    """The body-origin reference that holds the nozzle on ``nozzle`` (arm at its configured
    tilt), with the flatness feed-forward Omega_d, dOmega_d precomputed. ``"stable"``: the
    bounded inversion of :func:`aerial_print_env.flight.kinematics.body_reference`, derivatives
    of the body path; ``"quasi-static"``: p_b = p_n - R(a_n) r with the nozzle's derivatives.
    A nozzle reference whose arm follows the tool axis (``nozzle.follows_axis``) is inverted with
    the moving joint (:func:`aerial_print_env.flight.kinematics.body_reference_following`): the
    result carries the compensated yaw and joint angle with their derivatives."""
    from .controller import flat_feedforward

    arm = fleet.arm
    extra = {}
    if nozzle.follows_axis:
        p_b, _, _, yaw, theta = body_reference_following(
            nozzle.position, nozzle.tool_axis, nozzle.yaw, nozzle.arm_angle, nozzle.dt, arm.length_to_joint,
            arm.length_to_nozzle, inversion=inversion)
        _check_joint_range(theta, nozzle, arm)
        yaw_r, yaw_a = derivatives(yaw, nozzle.dt, 2)
        th_r, th_a = derivatives(theta, nozzle.dt, 2)
        extra = dict(yaw=yaw, yaw_rate=yaw_r, yaw_acceleration=yaw_a, arm_angle=theta, arm_rate=th_r,
                     arm_acceleration=th_a)
    else:
        p_b, _, _ = body_reference(nozzle.position, nozzle.yaw, nozzle.dt, arm.tilt, arm.length_to_joint,
                                   arm.length_to_nozzle, inversion=inversion)
    if inversion == "quasi-static":  # first approximation: the body moves like the nozzle
        vel, acc, jerk, snap = nozzle.velocity, nozzle.acceleration, nozzle.jerk, nozzle.snap
    else:
        vel, acc, jerk, snap = derivatives(p_b, nozzle.dt, 4)
    body = replace(nozzle, position=p_b, velocity=vel, acceleration=acc, jerk=jerk, snap=snap, **extra)
    omega_d, domega_d = np.empty_like(p_b), np.empty_like(p_b)
    for a in range(0, len(p_b), FEEDFORWARD_BLOCK):  # in blocks: bounded temporary memory
        rows = slice(a, a + FEEDFORWARD_BLOCK)
        omega_d[rows], domega_d[rows] = flat_feedforward(body.flat(rows))
    return replace(body, omega_d=omega_d, domega_d=domega_d)
