"""The fleet simulator's control tick, compiled: references, the SE(3) law, rotors, drag, pinning, extrusion.

Why: at the controller rate these run every tick for all UAVs; as numpy they were many small array
operations, more time than the controller itself. Explicit signatures (one compilation, cached on
disk with ``cache=True``). The arguments come in a few packed blocks with named layouts, declared
here beside the kernel that reads them (the track block is the mission's,
:data:`aerial_print_env.sim.mission.TRACK_OFFSET` ...).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..flight.kernel import lee_fleet
from .disturbances import quadratic_drag
from .mission import TRACK_LENGTH, TRACK_OFFSET, TRACK_START
from ..flight.kernel import P_MGC, G_GRAVITY
from .references import ARM_ANGLE, ARM_SERVO, BODY, BODY_ACC, BODY_VEL, DOMEGA_D, FLOW, OMEGA_D, REF_YAW

#: rows of the mask block (MASKS, N) that :func:`step_masks` writes
MASK_ALIVE, MASK_HELD, MASK_PINNED, MASK_PRINTING = 0, 1, 2, 3
MASKS = 4
#: columns of the actuator block (N, ACT_WIDTH): the UAV's MuJoCo body, its 4 rotor actuators, then its
#: arm servo (-1: none, or an arm that does not follow the tool axis)
ACT_BODY, ACT_ROTOR, ACT_ARM = 0, 1, 5
ACT_WIDTH = 6
#: the tick's scalars (float64): arm tilt (rad), controller period (s), drag 0.5 rho C_d A (kg/m; 0: no drag),
#: the arm's mass (kg) and lengths l_ex, l_g (m) for the centre-of-mass moment of a moving joint
SC_TILT, SC_DT, SC_K_DRAG, SC_ARM_MASS, SC_L_EX, SC_L_G = 0, 1, 2, 3, 4, 5
SC_WIDTH = 6
#: columns of the residual block (N, RES_WIDTH): added to the desired acceleration (m/s^2) and to
#: the position setpoint (m), world frame
RES_ACC, RES_POS = slice(0, 3), slice(3, 6)
RES_WIDTH = 6

# pool-row columns as compile-time constants (their layout: sim.references)
_POS, _VEL, _ACC, _OM, _DOM = BODY.start, BODY_VEL.start, BODY_ACC.start, OMEGA_D.start, DOMEGA_D.start
_YAW, _FLOW = REF_YAW, FLOW
_OFF, _START, _LEN = TRACK_OFFSET, TRACK_START, TRACK_LENGTH
_RES_ACC, _RES_POS = RES_ACC.start, RES_POS.start
_ARM, _SERVO, _MGC = ARM_ANGLE, ARM_SERVO, P_MGC.start


@njit("void(float32[:, :], int64[:, :], int64, float64[:, :])", cache=True, nogil=True)
def gather_rows(data, track, tick, out):  # noqa: ANN001, ANN201
    """Pool rows of every UAV at ``tick`` (clamped to its track) as float64 into ``out`` (N, width)."""
    for i in range(track.shape[0]):
        k = min(max(tick - track[i, _START], 0), track[i, _LEN] - 1)
        row = data[track[i, _OFF] + k]
        for j in range(row.shape[0]):
            out[i, j] = row[j]


@njit("void(float32[:, :], int64[:, :], int64, int64[:], int64, float64[:, :, :])", cache=True, nogil=True)
def gather_columns_ahead(data, track, tick, ahead, col, out):  # noqa: ANN001, ANN201
    """Columns ``col:col+3`` of every UAV's pool row ``ahead`` ticks ahead (L,) into ``out`` (N, L, 3)."""
    for i in range(track.shape[0]):
        for m in range(ahead.shape[0]):
            k = min(max(tick + ahead[m] - track[i, _START], 0), track[i, _LEN] - 1)
            r = track[i, _OFF] + k
            for j in range(3):
                out[i, m, j] = data[r, col + j]


_A1, _A2, _A3 = "float64[:]", "float64[:, :]", "float64[:, :, :]"
_TICK_SIGNATURE = (
    f"int64(float32[:, :], int64[:, :], int64, {_A2}, Tuple(({_A2}, {_A2}, {_A3}, {_A2})),"
    f" Tuple(({_A2}, {_A1}, {_A2}, boolean[:])), {_A2}, {_A2}, boolean[:, :], int64[:, :],"
    f" Tuple(({_A1}, {_A2}, {_A1}, {_A1})), UniTuple(int64[:], 4), {_A1}, {_A2}, {_A2}, {_A1}, {_A2}, {_A1},"
    " int64)")


@njit(_TICK_SIGNATURE, cache=True, nogil=True)
def control_tick(pool, track, tick, residual, measured, law, out, rows, masks, actuators, mj, pins,  # noqa: ANN001, ANN201
                 pin_val, wind, true_vel, material, vol, scalars, k_tick):  # noqa: ANN001
    """One controller tick of the fleet simulator, for every UAV:

    - its pool row at ``tick`` (``track``: the mission's block) into ``rows`` (float64), the
      ``residual`` block (``RES_*``) added;
    - the SE(3) law (:func:`aerial_print_env.flight.kernel.lee_fleet` with ``law`` = its packed
      parameters, gains, integral and saturation state; its output into ``out``) on the
      ``measured`` state (position, velocity, rotation, body rates); for a UAV whose arm follows
      the tool axis (an ``ACT_ARM`` servo) the parameters' centre-of-mass moment m g c first
      becomes the arm's at the row's ``ARM_ANGLE`` (:func:`aerial_print_env.flight.arm.arm_gravity_moment`);
    - the rotor thrusts into MuJoCo's ``ctrl`` (``mj`` = ctrl, xfrc_applied, qpos, qvel; the
      ``actuators`` block names each UAV's body and rotors), and the row's ``ARM_SERVO`` command
      into its arm servo's: zero thrust for UAVs not alive, while a docked, pinned UAV keeps its
      last commands so that MuJoCo can let it sleep;
    - with ``scalars[SC_K_DRAG]`` > 0, the quadratic air drag on the true velocity in the ``wind``
      into ``xfrc`` (zero for pinned UAVs);
    - the pinned UAVs held: ``pins`` = (qpos addresses, qvel addresses, arm qpos, arm qvel):
      ``qpos = pin_val``, ``qvel = 0``, the arm joints at the tilt and at rest;
    - the material each printing UAV extrudes in this tick, ``vol[k_tick]``: the reference flow
      times the period, at most what is left of ``material`` after the earlier ticks of the step.

    Returns the number of UAVs whose law gave a non-finite result (their thrust is zero)."""
    n = track.shape[0]
    pos, vel, rot, omega = measured
    P, gains, integral, saturated = law
    ctrl, xfrc, qpos, qvel = mj
    pin_q, pin_v, pin_arm_q, pin_arm_v = pins
    tilt, dt, k_drag = scalars[SC_TILT], scalars[SC_DT], scalars[SC_K_DRAG]
    alive, pinned, printing = masks[MASK_ALIVE], masks[MASK_PINNED], masks[MASK_PRINTING]
    for i in range(n):
        k = min(max(tick - track[i, _START], 0), track[i, _LEN] - 1)
        src = pool[track[i, _OFF] + k]
        for j in range(src.shape[0]):
            rows[i, j] = src[j]
        for j in range(3):
            rows[i, _POS + j] = rows[i, _POS + j] + residual[i, _RES_POS + j]
            rows[i, _ACC + j] = rows[i, _ACC + j] + residual[i, _RES_ACC + j]
        if actuators[i, ACT_ARM] >= 0:
            th, mg = rows[i, _ARM], scalars[SC_ARM_MASS] * gains[G_GRAVITY]
            P[i, _MGC] = -mg * scalars[SC_L_G] * math.sin(th)
            P[i, _MGC + 1] = 0.0
            P[i, _MGC + 2] = -mg * (scalars[SC_L_EX] + scalars[SC_L_G] * math.cos(th))
    bad = lee_fleet(pos, vel, rot, omega, rows[:, _POS:_POS + 3], rows[:, _VEL:_VEL + 3], rows[:, _ACC:_ACC + 3],
                    rows[:, _YAW], rows[:, _OM:_OM + 3], rows[:, _DOM:_DOM + 3], P, gains, integral, saturated, out)
    for i in range(n):
        if pinned[i] and alive[i]:
            continue  # a docked UAV keeps its last command: a changing ctrl would wake it in MuJoCo
        for r in range(4):
            ctrl[actuators[i, ACT_ROTOR + r]] = out[i, r] if alive[i] else 0.0
        if actuators[i, ACT_ARM] >= 0 and alive[i]:
            ctrl[actuators[i, ACT_ARM]] = rows[i, _SERVO]
    if k_drag > 0:
        f = np.empty((n, 3))
        quadratic_drag(wind, true_vel, k_drag, f)
        for i in range(n):
            for j in range(3):
                xfrc[actuators[i, ACT_BODY], j] = 0.0 if pinned[i] else f[i, j]
    for j in range(pin_q.shape[0]):
        qpos[pin_q[j]] = pin_val[j]
    for j in range(pin_v.shape[0]):
        qvel[pin_v[j]] = 0.0
    for j in range(pin_arm_q.shape[0]):
        qpos[pin_arm_q[j]] = tilt
        qvel[pin_arm_v[j]] = 0.0
    for i in range(n):
        if printing[i]:
            used = 0.0
            for kk in range(vol.shape[0]):
                used += vol[kk, i]
            vol[k_tick, i] = min(rows[i, _FLOW] * dt, max(material[i] - used, 0.0))
    return bad


@njit("boolean(float64[:], float64[:])", cache=True, nogil=True)
def all_finite(a, b):  # noqa: ANN001, ANN201
    """Whether every value of both arrays is finite (MuJoCo's qpos and qvel, once per step)."""
    for x in a:
        if not math.isfinite(x):
            return False
    for x in b:
        if not math.isfinite(x):
            return False
    return True


@njit("int64(int64[:], int64[:], int64, int64, int64, boolean[:, :])", cache=True, nogil=True)
def step_masks(phase, failure, docked, finished, printing, out):  # noqa: ANN001, ANN201
    """Per UAV, into ``out`` (MASKS, N): alive (no failure), held (docked or finished), pinned (held
    or failed), printing and alive (rows ``MASK_*``). Returns bit flags: 1 any pinned, 2 any printing."""
    flags = 0
    for i in range(phase.shape[0]):
        alive = failure[i] == 0
        held = phase[i] == docked or phase[i] == finished
        out[MASK_ALIVE, i], out[MASK_HELD, i], out[MASK_PINNED, i] = alive, held, held or not alive
        out[MASK_PRINTING, i] = phase[i] == printing and alive
        if out[MASK_PINNED, i]:
            flags |= 1
        if out[MASK_PRINTING, i]:
            flags |= 2
    return flags
