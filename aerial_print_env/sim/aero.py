"""The fleet's shared air: rotor downwash, rotor drag, and the wind load on the arm, per UAV.

One compiled function per physical effect, as gym-pybullet-drones' ``BaseAviary`` keeps them,
and one per-tick kernel (:func:`aero_tick`) that applies them all to the fleet:

- :func:`jet_speed`, the **downwash** of one UAV at a point: the rotor wake as one actuator disc of
  the total area A of the 4 rotors (their wakes merged, which they are within a few spans below;
  the detail under one UAV's own rotors is not resolved). Near the disc it is momentum theory's
  slipstream (Leishman 2006, ch. 2: the semi-infinite vortex cylinder): axial speed
  v(s) = v_h (1 + s / sqrt(s^2 + R^2)) at depth s below the disc, v_h = sqrt(T / (2 rho A)),
  R = sqrt(A / pi), a top hat of radius R sqrt(v_h / v) (mass conserved), 2 v_h far below. Where it
  would be faster than a round turbulent jet carrying the same momentum flux T, the wake is that
  jet (Pope 2000, sec. 5.1; Jain, Fortmuller & Mueller 2019 model multirotor downwash so): a
  Gaussian profile U_c exp(-ln 2 (r / r_half)^2) with half-width r_half = S s (S = 0.094, Hussein,
  Capp & George 1994, virtual origin at the disc) and U_c = sqrt(2 ln 2 T / (rho pi)) / r_half, so
  its momentum flux is T at every depth. That centreline decay is U_c = B U_J d_J / s with
  B = sqrt(ln 2 / 2) / S = 6.26 for the far wake's efflux U_J = 2 v_h, d_J = sqrt(2) R (measured
  round jets: B = 5.4-6.1), and the two meet about 6 efflux diameters below the disc, where a
  round jet's potential core ends. The jet is cut at ``jet_edge`` half-widths. It leaves along the
  UAV's -z body axis and is carried off by the airflow relative to the UAV (a straight, skewed
  wake, quasi-steady: the wake's travel time is neglected).
- :func:`rotor_drag`, the **rotor drag** (H-force and blade flapping) of the standard quadrotor
  model (RotorPy, Folk et al. 2023: -k_d omega_i v_perp per rotor; Faessler, Franchi & Scaramuzza
  2018): per rotor ``kappa`` times its momentum-theory mass flow rho A_r v_h,i times the airspeed
  in the rotor plane, i.e. c sqrt(T_i) with c = kappa sqrt(rho A_r / 2). kappa = 0.36 is RotorPy's
  Hummingbird k_d / sqrt(k_eta) over sqrt(rho A_r / 2) (r = 0.1 m), which scales it to any
  rotor radius and thrust.
- :func:`bluff_drag`, the body's quadratic drag 0.5 rho C_d A |u| u (as before, now at the local
  airspeed u: wind plus the other UAVs' downwash, minus the body's velocity).
- :func:`arm_wrench`, the **wind load on the arm** below its joint (cross-flow drag of a cylinder:
  only the airspeed normal to the link counts, Hoerner 1965) and on the extruder head (bluff),
  applied to the arm body at its centre of mass (the nozzle end, where MuJoCo's ``xfrc_applied``
  acts) with the link's moment about it, so that a passive joint feels it as a torque.

A UAV's own wake is left out for itself (its arm hangs between its rotor wakes, which the merged
disc does not resolve; their steady load is part of its trim). Pinned (docked, failed) UAVs do not
blow and take no load.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numba import njit

from ..config import Config

#: the aero kernel's scalars (float64): air density (kg/m^3), body drag 0.5 rho C_d A (kg/m), total
#: disc area of a UAV's rotors (m^2), jet spreading rate (-), jet cut in half-widths (-), rotor drag
#: c = kappa sqrt(rho A_r / 2) (kg^0.5 m^-0.5; 0: off), link drag 0.5 rho C_d d (kg/m^2), head drag
#: 0.5 rho C_d A (kg/m) (both 0: no arm load), arm lengths l_ex and l_g (m), downwash on (1) or off (0)
AE_RHO, AE_K_BODY, AE_DISC_AREA, AE_SPREAD, AE_EDGE, AE_ROTOR_DRAG = 0, 1, 2, 3, 4, 5
AE_K_LINK, AE_K_HEAD, AE_L_EX, AE_L_G, AE_DOWNWASH = 6, 7, 8, 9, 10
AE_WIDTH = 11
#: the points of a UAV at which the airspeed is evaluated (rows of the (N, POINTS, 3) blocks): the
#: body origin, the middle of the arm link below the joint, the nozzle tip
PT_BODY, PT_LINK, PT_NOZZLE = 0, 1, 2
POINTS = 3

_LN2 = math.log(2.0)


def aero_scalars(config: Config) -> np.ndarray:
    """The kernel's scalar block (``AE_*``) from the scenario's wind and aero sections and the fleet."""
    sc, fleet = config.scenario, config.fleet
    aero, rho = sc.aero, sc.wind.air_density
    rotor_area = math.pi * fleet.uav.rotor_radius ** 2
    out = np.zeros(AE_WIDTH)
    out[AE_RHO] = rho
    out[AE_K_BODY] = 0.5 * rho * sc.wind.drag_area
    out[AE_DISC_AREA] = 4.0 * rotor_area
    out[AE_SPREAD], out[AE_EDGE] = aero.jet_spread, aero.jet_edge
    out[AE_ROTOR_DRAG] = aero.rotor_drag_factor * math.sqrt(rho * rotor_area / 2.0) if aero.rotor_drag else 0.0
    if aero.arm_load:
        out[AE_K_LINK] = 0.5 * rho * aero.arm_link_cd * aero.arm_link_diameter
        out[AE_K_HEAD] = 0.5 * rho * aero.extruder_drag_area
    out[AE_L_EX], out[AE_L_G] = fleet.arm.length_to_joint, fleet.arm.length_to_nozzle
    out[AE_DOWNWASH] = 1.0 if aero.downwash else 0.0
    return out


@njit("float64(float64, float64, float64, float64, float64, float64, float64)", cache=True, nogil=True)
def jet_speed(s, r, thrust, rho, area, spread, edge):  # noqa: ANN001, ANN201
    """Downwash speed (m/s, along the jet) at depth ``s`` below the disc and ``r`` from its axis, for
    a total thrust ``thrust`` (N) on disc area ``area`` (m^2): the slipstream, then the round jet."""
    if s <= 0.0 or thrust <= 0.0:
        return 0.0
    v_h = math.sqrt(thrust / (2.0 * rho * area))
    radius = math.sqrt(area / math.pi)
    near = v_h * (1.0 + s / math.sqrt(s * s + radius * radius))
    half = spread * s
    far = math.sqrt(2.0 * _LN2 * thrust / (rho * math.pi)) / half
    if near <= far:
        return near if r <= radius * math.sqrt(v_h / near) else 0.0
    if r > edge * half:
        return 0.0
    q = r / half
    return far * math.exp(-_LN2 * q * q)


@njit("void(float64[:, :, :], float64[:, :], float64[:, :], float64[:], boolean[:], float64[:, :], float64[:],"
      " float64[:, :, :])", cache=True, nogil=True)
def add_downwash(points, origin, axis, thrust, blowing, carrier, scalars, air):  # noqa: ANN001, ANN201
    """Add every blowing UAV's wake to the airspeed ``air`` (N, P, 3) at the other UAVs' ``points``
    (N, P, 3): UAV i's disc at ``origin[i]``, its induced flow along the unit ``axis[i]`` (-z body),
    its wake carried along ``axis[i] * 2 v_h + carrier[i]`` (the air's velocity relative to it)."""
    rho, area = scalars[AE_RHO], scalars[AE_DISC_AREA]
    spread, edge = scalars[AE_SPREAD], scalars[AE_EDGE]
    n, p = points.shape[0], points.shape[1]
    for i in range(n):
        if not blowing[i] or thrust[i] <= 0.0:
            continue
        far = 2.0 * math.sqrt(thrust[i] / (2.0 * rho * area))
        d0 = far * axis[i, 0] + carrier[i, 0]
        d1 = far * axis[i, 1] + carrier[i, 1]
        d2 = far * axis[i, 2] + carrier[i, 2]
        norm = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if norm < 1e-9:  # descending into its own wake as fast as it leaves: no wake left behind
            continue
        d0, d1, d2 = d0 / norm, d1 / norm, d2 / norm
        for j in range(n):
            if j == i:
                continue
            for k in range(p):
                x0 = points[j, k, 0] - origin[i, 0]
                x1 = points[j, k, 1] - origin[i, 1]
                x2 = points[j, k, 2] - origin[i, 2]
                s = x0 * d0 + x1 * d1 + x2 * d2
                if s <= 0.0:
                    continue
                e0, e1, e2 = x0 - s * d0, x1 - s * d1, x2 - s * d2
                w = jet_speed(s, math.sqrt(e0 * e0 + e1 * e1 + e2 * e2), thrust[i], rho, area, spread, edge)
                if w > 0.0:
                    for c in range(3):
                        air[j, k, c] += w * axis[i, c]


@njit("void(float64[:], float64, float64[:])", cache=True, nogil=True)
def bluff_drag(u, k, out):  # noqa: ANN001, ANN201
    """Quadratic drag k |u| u of a bluff body at airspeed ``u`` (air minus body, (3,)) into ``out``."""
    s = k * math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    for c in range(3):
        out[c] = s * u[c]


@njit("void(float64[:], float64[:], float64[:], float64, float64[:])", cache=True, nogil=True)
def rotor_drag(u, z_body, thrusts, c_drag, out):  # noqa: ANN001, ANN201
    """Rotor drag c sum_i sqrt(T_i) u_perp into ``out`` (3,): ``u`` the airspeed (air minus body),
    ``z_body`` the rotor axis (unit), ``thrusts`` the rotor thrusts (N); along the in-plane airspeed."""
    along = u[0] * z_body[0] + u[1] * z_body[1] + u[2] * z_body[2]
    root = 0.0
    for r in range(thrusts.shape[0]):
        root += math.sqrt(max(thrusts[r], 0.0))
    for c in range(3):
        out[c] = c_drag * root * (u[c] - along * z_body[c])


@njit("void(float64[:], float64[:], float64[:], float64[:], float64, float64, float64, float64[:])",
      cache=True, nogil=True)
def arm_wrench(u_link, u_head, joint, nozzle, k_link, k_head, length, out):  # noqa: ANN001, ANN201
    """Force and torque (6,) on the arm body about its centre of mass at the ``nozzle``: cross-flow
    drag k_link l |u_n| u_n of the link from ``joint`` to ``nozzle`` (u_n: ``u_link`` normal to it)
    at its middle, plus the head's k_head |u| u at the nozzle."""
    e0, e1, e2 = nozzle[0] - joint[0], nozzle[1] - joint[1], nozzle[2] - joint[2]
    norm = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    if norm > 0.0:
        e0, e1, e2 = e0 / norm, e1 / norm, e2 / norm
    a = u_link[0] * e0 + u_link[1] * e1 + u_link[2] * e2
    n0, n1, n2 = u_link[0] - a * e0, u_link[1] - a * e1, u_link[2] - a * e2
    s = k_link * length * math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    f0, f1, f2 = s * n0, s * n1, s * n2
    h = k_head * math.sqrt(u_head[0] * u_head[0] + u_head[1] * u_head[1] + u_head[2] * u_head[2])
    out[0], out[1], out[2] = f0 + h * u_head[0], f1 + h * u_head[1], f2 + h * u_head[2]
    r0, r1, r2 = 0.5 * (joint[0] - nozzle[0]), 0.5 * (joint[1] - nozzle[1]), 0.5 * (joint[2] - nozzle[2])
    out[3], out[4], out[5] = r1 * f2 - r2 * f1, r2 * f0 - r0 * f2, r0 * f1 - r1 * f0


@njit("void(float64[:, :], float64[:, :], float64[:, :, :], float64[:, :], float64[:], float64[:], float64[:],"
      " float64[:, :, :], float64[:, :, :])", cache=True, nogil=True)
def arm_points(pos, vel, rot, omega, arm, arm_rate, scalars, points, velocity):  # noqa: ANN001, ANN201
    """Each UAV's ``PT_*`` points (N, POINTS, 3) and their velocities (world frame): the body origin,
    the link's middle below the joint and the nozzle, for the arm at angle ``arm`` turning at
    ``arm_rate`` about the body y axis (``omega``: body rates in the body frame)."""
    l_ex, l_g = scalars[AE_L_EX], scalars[AE_L_G]
    for i in range(pos.shape[0]):
        sa, ca = math.sin(arm[i]), math.cos(arm[i])
        for k in range(POINTS):
            f = 0.0 if k == PT_BODY else (0.5 if k == PT_LINK else 1.0)
            if k == PT_BODY:
                b0, b1, b2, db0, db2 = 0.0, 0.0, 0.0, 0.0, 0.0
            else:
                b0, b1, b2 = -f * l_g * sa, 0.0, -l_ex - f * l_g * ca
                db0, db2 = -f * l_g * ca * arm_rate[i], f * l_g * sa * arm_rate[i]
            w0, w1, w2 = omega[i, 0], omega[i, 1], omega[i, 2]
            v0 = w1 * b2 - w2 * b1 + db0  # omega x b + d b / dt in the body frame
            v1 = w2 * b0 - w0 * b2
            v2 = w0 * b1 - w1 * b0 + db2
            for c in range(3):
                points[i, k, c] = pos[i, c] + rot[i, c, 0] * b0 + rot[i, c, 1] * b1 + rot[i, c, 2] * b2
                velocity[i, k, c] = vel[i, c] + rot[i, c, 0] * v0 + rot[i, c, 1] * v1 + rot[i, c, 2] * v2


_AERO_SIGNATURE = ("void(float64[:, :], float64[:, :], float64[:, :, :], float64[:, :], float64[:], float64[:],"
                   " float64[:, :], float64[:], int64[:, :], boolean[:], int64[:], float64[:, :], float64[:],"
                   " float64[:, :, :])")


@njit(_AERO_SIGNATURE, cache=True, nogil=True)
def aero_tick(pos, vel, rot, omega, arm, arm_rate, wind, ctrl, actuators, pinned, arm_body, xfrc,  # noqa: ANN001, ANN201
              scalars, air):  # noqa: ANN001
    """The aerodynamic loads of one controller tick into MuJoCo's ``xfrc`` (rows of each UAV's body,
    ``actuators[:, 0]``, and of its arm body ``arm_body``): the local airspeed at every UAV's points
    (the ``wind`` (N, 3) or one shared row (1, 3), plus the other UAVs' downwash at their current
    rotor commands ``ctrl[actuators[:, 1:5]]`` and attitude), then on the body the bluff drag and
    the rotor drag, on the arm body the link's and the head's load (zero for ``pinned`` UAVs).
    ``air`` (N, POINTS, 3) returns the airspeed of each point relative to it (air minus point)."""
    n = pos.shape[0]
    points = np.empty((n, POINTS, 3))
    pvel = np.empty((n, POINTS, 3))
    arm_points(pos, vel, rot, omega, arm, arm_rate, scalars, points, pvel)
    shared = wind.shape[0] == 1
    thrust = np.zeros(n)
    rotors = np.empty((n, 4))
    axis = np.empty((n, 3))
    carrier = np.empty((n, 3))
    blowing = np.empty(n, dtype=np.bool_)
    for i in range(n):
        w = 0 if shared else i
        for r in range(4):
            rotors[i, r] = ctrl[actuators[i, 1 + r]]
            thrust[i] += rotors[i, r]
        blowing[i] = not pinned[i]
        for c in range(3):
            axis[i, c] = -rot[i, c, 2]
            carrier[i, c] = wind[w, c] - vel[i, c]
            for k in range(POINTS):
                air[i, k, c] = wind[w, c]
    if scalars[AE_DOWNWASH] > 0.0:
        add_downwash(points, pos, axis, thrust, blowing, carrier, scalars, air)
    for i in range(n):
        for k in range(POINTS):
            for c in range(3):
                air[i, k, c] -= pvel[i, k, c]
    f_body = np.empty(3)
    f_rotor = np.empty(3)
    z_body = np.empty(3)
    wrench = np.zeros(6)
    joint = np.empty(3)
    loaded = scalars[AE_K_LINK] > 0.0 or scalars[AE_K_HEAD] > 0.0
    for i in range(n):
        b, a = actuators[i, 0], arm_body[i]
        if pinned[i]:
            for c in range(6):
                xfrc[b, c] = 0.0
                xfrc[a, c] = 0.0
            continue
        for c in range(3):
            z_body[c] = rot[i, c, 2]
        bluff_drag(air[i, PT_BODY], scalars[AE_K_BODY], f_body)
        rotor_drag(air[i, PT_BODY], z_body, rotors[i], scalars[AE_ROTOR_DRAG], f_rotor)
        for c in range(3):
            xfrc[b, c] = f_body[c] + f_rotor[c]
        if loaded:
            for c in range(3):
                joint[c] = 2.0 * points[i, PT_LINK, c] - points[i, PT_NOZZLE, c]
            arm_wrench(air[i, PT_LINK], air[i, PT_NOZZLE], joint, points[i, PT_NOZZLE], scalars[AE_K_LINK],
                       scalars[AE_K_HEAD], scalars[AE_L_G], wrench)
            for c in range(6):
                xfrc[a, c] = wrench[c]


def arm_bodies(model: mujoco.MjModel, n: int) -> np.ndarray:
    """The MuJoCo body id of each UAV's arm (``uav_{i}_arm``), (N,) int64."""
    ids = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"uav_{i}_arm") for i in range(n)],
                   dtype=np.int64)
    if np.any(ids < 0):
        raise ValueError(f"the model has no arm body for UAVs {np.flatnonzero(ids < 0).tolist()}")
    return ids


__all__ = ["AE_WIDTH", "POINTS", "PT_BODY", "PT_LINK", "PT_NOZZLE", "aero_scalars", "aero_tick", "add_downwash",
           "arm_bodies", "arm_points", "arm_wrench", "bluff_drag", "jet_speed", "rotor_drag"]
