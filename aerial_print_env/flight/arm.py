r"""The actuated arm follows the tool axis: yaw and joint angle per move, their transitions, the servo.

The arm's one joint turns about the body y axis (:mod:`aerial_print_env.flight.kinematics`), so
in the world the tool axis is R R_y(theta) e3: the yaw psi turns the arm's plane (the body x-z
plane) and theta tilts the extruder inside it. For a level body R = R_z(psi) and a tool axis
a = (sin t cos phi, sin t sin phi, cos t) (t its angle from the vertical, phi its azimuth) is
reached by (psi, theta) = (phi, t) or (phi + pi, -t); a vertical axis leaves psi free (held).

How the reference gets its yaw and joint angle (why each step):

1. Per move, the *nominal* pair for a level body (:func:`move_targets`): of the two solutions the
   one reached sooner from the previous move's (the shorter way round in yaw, the smaller joint
   change), so consecutive moves never flip the arm. A tool axis beyond ``arm.joint_range`` from
   the vertical is refused, naming the chunk and the move.
2. Transitions (:func:`transition_profile`): where the nominal pair changes it moves along a
   quintic smooth step (value, rate and acceleration continuous; rate and acceleration within
   ``arm.max_rate``/``max_acceleration`` and ``flight.max_yaw_rate``/``max_yaw_acceleration``),
   placed in the travel move before the change (or after it) so extrusion keeps its axis; the
   rest pose (``flight.yaw``, ``arm.tilt``) at both ends of a reference moves to the first move's
   pair while the UAV hovers (the reference holds long enough for it).
3. Attitude compensation (:func:`compensate`): the body is not level, it leans with its
   acceleration (flatness: b3 along a_b + g e3). Given b3, the yaw is corrected so that the
   arm's plane contains the planned axis a_d (b2 . a_d = 0: b1c(psi) orthogonal to the
   horizontal part of a_d x b3, the root nearer the nominal yaw) and theta is the angle of a_d in
   that plane, atan2(b1 . a_d, b3 . a_d); then R R_y(theta) e3 = a_d exactly. The yaw
   correction grows as 1 / sin t: it is blended in smoothly between ``BLEND_TILT`` (none) and
   three times that (full) and bounded smoothly by ``MAX_YAW_CORRECTION``; below, only theta
   compensates (the error left is the body's lean across the arm plane, ~1.5 deg at 0.25 m/s^2).
   :func:`aerial_print_env.flight.kinematics.body_reference_following` runs this inside the arm
   inversion's iteration, since the lean depends on where the body must be.
4. The servo (:func:`servo_command`): MuJoCo's position servo applies kp (u - q) - kv q'; the
   command u = theta + (I theta'' + m G l_g sin theta + (kv + c) theta') / kp adds the
   feed-forward of the joint's inertia, the load's moment under the specific force G = |a_b + g e3|
   along -b3 and the damping, so the servo tracks the reference without a standing error. The
   arm's reaction on the body is MuJoCo's; the controller's centre-of-mass moment follows theta
   (:func:`arm_gravity_moment`).
"""

from __future__ import annotations

import math

import numpy as np

from ..config.fleet import ArmConfig
from ..config.flight import FlightConfig
from .params import GRAVITY

VERTICAL_TILT = 1e-6  #: a tool axis closer than this to the vertical (rad) sets no yaw
BLEND_TILT = math.radians(10.0)  #: yaw compensation: none below this tilt of the axis, full above three times it
MAX_YAW_CORRECTION = math.radians(6.0)  #: the yaw compensation saturates smoothly at this, rad
MIN_TRANSITION_S = 0.2  #: shortest planned transition, s
SERVO_DAMPING_RATIO = 0.7  #: of the actuated joint's position servo
#: quintic smooth step s(u) = 10u^3 - 15u^4 + 6u^5: peak rate 15/8, peak acceleration 10/sqrt(3) (unit step, time)
PEAK_RATE, PEAK_ACCELERATION = 15.0 / 8.0, 10.0 / math.sqrt(3.0)


def wrap(angle: np.ndarray | float) -> np.ndarray:
    """Angles wrapped into [-pi, pi)."""
    return (np.asarray(angle, float) + math.pi) % (2.0 * math.pi) - math.pi


def axis_angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between unit vectors a and b (..., 3), degrees (atan2 form: exact near 0)."""
    c = np.linalg.norm(np.cross(a, b), axis=-1)
    return np.degrees(np.arctan2(c, np.einsum("...i,...i->...", a, b)))


def level_axis(yaw: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Tool axis (..., 3) of a level body at ``yaw`` with joint angle ``theta``: R_z(psi) R_y(theta) e3."""
    yaw, theta = np.asarray(yaw, float), np.asarray(theta, float)
    s = np.sin(theta)
    return np.stack((s * np.cos(yaw), s * np.sin(yaw), np.cos(theta)), -1)


def move_targets(axis: np.ndarray, yaw0: float, theta0: float, arm: ArmConfig, flight: FlightConfig,
                 chunk: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Nominal yaw and joint angle (M,) per move for the tool axes (M, 3), starting from the pose
    (``yaw0``, ``theta0``); yaw unwrapped (continuous). Raises ValueError for an axis beyond the
    joint's range, naming ``chunk`` and the move."""
    axis = np.asarray(axis, float)
    m = len(axis)
    yaw, theta = np.empty(m), np.empty(m)
    if m == 0:
        return yaw, theta
    norm = np.linalg.norm(axis, axis=1)
    if np.any(~np.isfinite(norm)) or np.any(norm < 1e-9):
        j = int(np.flatnonzero(~(norm >= 1e-9))[0])
        raise ValueError(f"chunk {'?' if chunk is None else chunk}: toolpath move {j} has no tool axis ({axis[j]})")
    a = axis / norm[:, None]
    tilt = np.arccos(np.clip(a[:, 2], -1.0, 1.0))
    bad = np.flatnonzero(tilt > arm.joint_range + 1e-9)
    if len(bad):
        j = int(bad[0])
        raise ValueError(
            f"chunk {'?' if chunk is None else chunk}: toolpath move {j} asks for tool axis "
            f"({a[j, 0]:.3f}, {a[j, 1]:.3f}, {a[j, 2]:.3f}), {math.degrees(tilt[j]):.1f} deg from the vertical,"
            f" beyond the arm joint's range of {math.degrees(arm.joint_range):.1f} deg (fleet.arm.joint_range)")
    change = np.r_[True, np.any(a[1:] != a[:-1], axis=1)]
    starts = np.flatnonzero(change)
    ends = np.r_[starts[1:], m]
    py, pt = float(yaw0), float(theta0)
    for s0, s1 in zip(starts, ends):  # one pass over the runs of equal axes (few)
        t = float(tilt[s0])
        if t < VERTICAL_TILT:
            py, pt = py, 0.0
        else:
            phi = math.atan2(a[s0, 1], a[s0, 0])
            best = None
            for psi, th in ((phi, t), (phi + math.pi, -t)):
                psi_c = py + float(wrap(psi - py))
                cost = max(abs(psi_c - py) / flight.max_yaw_rate, abs(th - pt) / arm.max_rate)
                if best is None or cost < best[0] - 1e-12:
                    best = (cost, psi_c, th)
            py, pt = best[1], best[2]
        yaw[s0:s1], theta[s0:s1] = py, pt
    return yaw, theta


def transition_time(d_yaw: float, d_theta: float, arm: ArmConfig, flight: FlightConfig) -> float:
    """Duration of a smooth-step transition by (d_yaw, d_theta) within the rate and acceleration limits, s."""
    dy, dt_ = abs(d_yaw), abs(d_theta)
    return max(MIN_TRANSITION_S, PEAK_RATE * dy / flight.max_yaw_rate, PEAK_RATE * dt_ / arm.max_rate,
               math.sqrt(PEAK_ACCELERATION * dy / flight.max_yaw_acceleration),
               math.sqrt(PEAK_ACCELERATION * dt_ / arm.max_acceleration))


def smooth_step(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The quintic step s(u) and its first two derivatives in u, u clipped to [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    return (u ** 3 * (10.0 - 15.0 * u + 6.0 * u * u), 30.0 * u * u * (1.0 - u) ** 2,
            60.0 * u * (1.0 - u) * (1.0 - 2.0 * u))


def transition_profile(t: np.ndarray, value0: float, steps: list[tuple[float, float, float]]
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Value, rate and acceleration (K,) on times ``t``: ``value0`` plus smooth steps
    (start time, duration, size) superposed."""
    v = np.full(len(t), float(value0))
    dv, ddv = np.zeros(len(t)), np.zeros(len(t))
    for t0, dur, size in steps:
        if size == 0.0:
            continue
        i0, i1 = np.searchsorted(t, [t0, t0 + dur])
        v[i1:] += size
        if i1 > i0:
            s, ds, dds = smooth_step((t[i0:i1] - t0) / dur)
            v[i0:i1] += size * s
            dv[i0:i1] += size * ds / dur
            ddv[i0:i1] += size * dds / dur ** 2
    return v, dv, ddv


def compensate(axis: np.ndarray, b3: np.ndarray, yaw_nominal: np.ndarray, theta_nominal: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """Yaw and joint angle (K,) that put the tool axis on ``axis`` (K, 3) for a body whose b3 is
    ``b3`` (K, 3) (step 3 of the module docstring)."""
    w = np.cross(axis, b3)
    psi = np.arctan2(w[:, 1], w[:, 0]) + 0.5 * math.pi
    d = wrap(psi - yaw_nominal)
    d = np.where(np.abs(d) > 0.5 * math.pi, wrap(d - math.pi), d)  # the root nearer the nominal yaw
    blend, _, _ = smooth_step((np.abs(theta_nominal) - BLEND_TILT) / (2.0 * BLEND_TILT))
    yaw = yaw_nominal + blend * MAX_YAW_CORRECTION * np.tanh(d / MAX_YAW_CORRECTION)
    b1c = np.stack((np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)), -1)
    b2 = np.cross(b3, b1c)
    b2 /= np.linalg.norm(b2, axis=1, keepdims=True)
    b1 = np.cross(b2, b3)
    theta = np.arctan2(np.einsum("ij,ij->i", b1, axis), np.einsum("ij,ij->i", b3, axis))
    return yaw, theta


def joint_inertia(arm: ArmConfig) -> float:
    """The arm's moment of inertia about its hinge (the MJCF's point mass plus its own 2 cm gyration), kg m^2."""
    m = max(arm.mass, 1e-6)
    i_pt = m * 0.02 ** 2
    return m * arm.length_to_nozzle ** 2 + i_pt


def servo_gains(arm: ArmConfig) -> tuple[float, float]:
    """Position and velocity gains (kp N m/rad, kv N m s/rad) of the actuated joint's servo."""
    return arm.servo_kp, 2.0 * SERVO_DAMPING_RATIO * math.sqrt(arm.servo_kp * joint_inertia(arm))


def servo_command(theta: np.ndarray, rate: np.ndarray, acceleration: np.ndarray, specific_force: np.ndarray,
                  arm: ArmConfig) -> np.ndarray:
    """The position servo's command (K,) that holds the joint on (theta, rate, acceleration) under
    the specific force G (K,) along -b3 (step 4 of the module docstring), rad."""
    kp, kv = servo_gains(arm)
    if kp <= 0:
        return np.asarray(theta, float).copy()
    load = max(arm.mass, 1e-6) * arm.length_to_nozzle * np.asarray(specific_force, float) * np.sin(theta)
    return theta + (joint_inertia(arm) * acceleration + load + (kv + arm.damping) * rate) / kp


def arm_gravity_moment(theta: np.ndarray, arm: ArmConfig, gravity: float = GRAVITY) -> np.ndarray:
    """m g c (..., 3) in the body frame for the arm at ``theta``: the controller's centre-of-mass
    moment term (:mod:`aerial_print_env.flight.controller`), m_arm g r(theta)."""
    th = np.asarray(theta, float)
    l_ex, l_g = arm.length_to_joint, arm.length_to_nozzle
    return arm.mass * gravity * np.stack((-l_g * np.sin(th), np.zeros_like(th), -l_ex - l_g * np.cos(th)), -1)
