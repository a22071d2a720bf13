"""The compiled hot path of :class:`~aerial_print_env.flight.controller.SE3Controller`: the whole
Lee 2010 law and the saturating allocation for every UAV of the fleet in one numba call.

Why compiled: the law is a few hundred flops per UAV, but as numpy it is ~60 small array
operations whose per-call overhead (~200 us for one UAV) exceeded the physics it controls.
The kernel loops over the UAVs inside the compiled code (one call for the fleet, no Python loop)
and costs ~3 us per call, mostly argument unboxing.

It is compiled once with one explicit signature (float64 arrays of any layout, so contiguous
state arrays and strided pool-row views share the same machine code) and cached on disk
(``cache=True``): the first import in a fresh checkout compiles it in a few seconds, later
imports load it in well under a second. Packed per-UAV parameters ``P`` (N, PARAM_WIDTH) and
the packed output ``out`` (N, OUT_WIDTH) keep the argument count low; the column layouts are
the ``P_*`` and ``O_*`` slices below. The law and its symbols are documented in
:mod:`aerial_print_env.flight.controller`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# packed parameters per UAV
P_MASS, P_J, P_MGC, P_AINV, P_TMAX = 0, slice(1, 10), slice(10, 13), slice(13, 29), 29
PARAM_WIDTH = 30
# packed outputs per UAV
O_THRUSTS, O_F, O_M, O_EX, O_EV, O_ER, O_EW, O_RD, O_SAT, O_BAD = (
    slice(0, 4), 4, slice(5, 8), slice(8, 11), slice(11, 14), slice(14, 17), slice(17, 20), slice(20, 29), 29, 30)
OUT_WIDTH = 31
# gains vector
G_KX, G_KV, G_KR, G_KOMEGA, G_KI, G_DT, G_ILIM, G_GRAVITY = range(8)
GAINS_WIDTH = 8

_A2 = "float64[:, :]"
_A1 = "float64[:]"
_SIGNATURE = (f"int64({_A2}, {_A2}, float64[:, :, :], {_A2}, {_A2}, {_A2}, {_A2}, {_A1}, {_A2}, {_A2},"
              f" {_A2}, {_A1}, {_A2}, boolean[:], {_A2})")


@njit(cache=True)
def _max_scale(b0, b1, b2, b3, d0, d1, d2, d3, tmax):
    """Largest s in [0, 1] with b + s d inside [0, tmax] for all four rotors."""
    s = np.inf
    for b, d in ((b0, d0), (b1, d1), (b2, d2), (b3, d3)):
        if d > 1e-12:
            lim = (tmax - b) / d
        elif d < -1e-12:
            lim = b / -d
        else:
            lim = np.inf
        if lim < s:
            s = lim
    return min(max(s, 0.0), 1.0)


@njit(_SIGNATURE, cache=True, nogil=True)
def lee_fleet(pos, vel, rot, omega, ref_pos, ref_vel, ref_acc, yaw, omega_d, domega_d,
              P, gains, integral, saturated, out):
    """Rotor thrusts and the law's intermediates for every UAV into ``out``; updates the
    integral (when ki > 0) and the saturation flags of the valid UAVs; returns the number of
    UAVs with a non-finite result (commanded zero thrust, flagged in ``out[:, O_BAD]``)."""
    kx, kv, kr, kw = gains[G_KX], gains[G_KV], gains[G_KR], gains[G_KOMEGA]
    ki, dt, ilim, g = gains[G_KI], gains[G_DT], gains[G_ILIM], gains[G_GRAVITY]
    n_bad = 0
    for i in range(pos.shape[0]):
        m = P[i, 0]
        ex0, ex1, ex2 = pos[i, 0] - ref_pos[i, 0], pos[i, 1] - ref_pos[i, 1], pos[i, 2] - ref_pos[i, 2]
        ev0, ev1, ev2 = vel[i, 0] - ref_vel[i, 0], vel[i, 1] - ref_vel[i, 1], vel[i, 2] - ref_vel[i, 2]
        a0 = ref_acc[i, 0] - kx * ex0 - kv * ev0
        a1 = ref_acc[i, 1] - kx * ex1 - kv * ev1
        a2 = ref_acc[i, 2] - kx * ex2 - kv * ev2 + g
        i0, i1, i2 = integral[i, 0], integral[i, 1], integral[i, 2]
        if ki > 0.0:
            if not saturated[i]:
                i0 = min(max(i0 + ex0 * dt, -ilim), ilim)
                i1 = min(max(i1 + ex1 * dt, -ilim), ilim)
                i2 = min(max(i2 + ex2 * dt, -ilim), ilim)
            a0 -= ki * i0
            a1 -= ki * i1
            a2 -= ki * i2
        F0, F1, F2 = m * a0, m * a1, m * a2
        # R columns: R[:, k] = rot[i, :, k]
        f = F0 * rot[i, 0, 2] + F1 * rot[i, 1, 2] + F2 * rot[i, 2, 2]
        nf = math.sqrt(F0 * F0 + F1 * F1 + F2 * F2)
        b30, b31, b32 = F0 / nf, F1 / nf, F2 / nf
        c0, c1 = math.cos(yaw[i]), math.sin(yaw[i])  # b1c = (c0, c1, 0)
        x0, x1, x2 = -b32 * c1, b32 * c0, b30 * c1 - b31 * c0  # b3 x b1c
        nx = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        b20, b21, b22 = x0 / nx, x1 / nx, x2 / nx
        b10 = b21 * b32 - b22 * b31  # b2 x b3
        b11 = b22 * b30 - b20 * b32
        b12 = b20 * b31 - b21 * b30
        # A = R^T R_d, A[j, k] = R[:, j] . Rd[:, k]
        A = np.empty((3, 3))
        for j in range(3):
            r0, r1, r2 = rot[i, 0, j], rot[i, 1, j], rot[i, 2, j]
            A[j, 0] = r0 * b10 + r1 * b11 + r2 * b12
            A[j, 1] = r0 * b20 + r1 * b21 + r2 * b22
            A[j, 2] = r0 * b30 + r1 * b31 + r2 * b32
        er0 = 0.5 * (A[1, 2] - A[2, 1])
        er1 = 0.5 * (A[2, 0] - A[0, 2])
        er2 = 0.5 * (A[0, 1] - A[1, 0])
        od0, od1, od2 = omega_d[i, 0], omega_d[i, 1], omega_d[i, 2]
        dd0, dd1, dd2 = domega_d[i, 0], domega_d[i, 1], domega_d[i, 2]
        wd0 = A[0, 0] * od0 + A[0, 1] * od1 + A[0, 2] * od2
        wd1 = A[1, 0] * od0 + A[1, 1] * od1 + A[1, 2] * od2
        wd2 = A[2, 0] * od0 + A[2, 1] * od1 + A[2, 2] * od2
        dw0 = A[0, 0] * dd0 + A[0, 1] * dd1 + A[0, 2] * dd2
        dw1 = A[1, 0] * dd0 + A[1, 1] * dd1 + A[1, 2] * dd2
        dw2 = A[2, 0] * dd0 + A[2, 1] * dd1 + A[2, 2] * dd2
        w0, w1, w2 = omega[i, 0], omega[i, 1], omega[i, 2]
        ew0, ew1, ew2 = w0 - wd0, w1 - wd1, w2 - wd2
        J = P[i, 1:10]
        jw0 = J[0] * w0 + J[1] * w1 + J[2] * w2
        jw1 = J[3] * w0 + J[4] * w1 + J[5] * w2
        jw2 = J[6] * w0 + J[7] * w1 + J[8] * w2
        # inner = kR e_R + kOmega e_Omega + Omega x w_d - dw_d
        n0 = kr * er0 + kw * ew0 + (w1 * wd2 - w2 * wd1) - dw0
        n1 = kr * er1 + kw * ew1 + (w2 * wd0 - w0 * wd2) - dw1
        n2 = kr * er2 + kw * ew2 + (w0 * wd1 - w1 * wd0) - dw2
        # m g c x R^T e3 (R^T e3 = row 2 of R)
        g0, g1, g2 = P[i, 10], P[i, 11], P[i, 12]
        e0, e1, e2 = rot[i, 2, 0], rot[i, 2, 1], rot[i, 2, 2]
        M0 = (w1 * jw2 - w2 * jw1) + (g1 * e2 - g2 * e1) - (J[0] * n0 + J[1] * n1 + J[2] * n2)
        M1 = (w2 * jw0 - w0 * jw2) + (g2 * e0 - g0 * e2) - (J[3] * n0 + J[4] * n1 + J[5] * n2)
        M2 = (w0 * jw1 - w1 * jw0) + (g0 * e1 - g1 * e0) - (J[6] * n0 + J[7] * n1 + J[8] * n2)
        o = out[i]
        o[8], o[9], o[10], o[11], o[12], o[13] = ex0, ex1, ex2, ev0, ev1, ev2
        o[14], o[15], o[16], o[17], o[18], o[19] = er0, er1, er2, ew0, ew1, ew2
        o[20], o[21], o[22] = b10, b20, b30  # R_d row-major
        o[23], o[24], o[25] = b11, b21, b31
        o[26], o[27], o[28] = b12, b22, b32
        bad = not (math.isfinite(f) and math.isfinite(M0) and math.isfinite(M1) and math.isfinite(M2))
        if bad:
            n_bad += 1
            f = M0 = M1 = M2 = 0.0
        o[4], o[5], o[6], o[7] = f, M0, M1, M2
        o[30] = 1.0 if bad else 0.0
        # allocation: T = A^-1 [f, M]; saturate keeping thrust, then roll/pitch, then yaw
        Ai = P[i, 13:29]
        tmax = P[i, 29]
        t0 = Ai[0] * f + Ai[1] * M0 + Ai[2] * M1 + Ai[3] * M2
        t1 = Ai[4] * f + Ai[5] * M0 + Ai[6] * M1 + Ai[7] * M2
        t2 = Ai[8] * f + Ai[9] * M0 + Ai[10] * M1 + Ai[11] * M2
        t3 = Ai[12] * f + Ai[13] * M0 + Ai[14] * M1 + Ai[15] * M2
        inside = (t0 >= 0.0 and t1 >= 0.0 and t2 >= 0.0 and t3 >= 0.0
                  and t0 <= tmax and t1 <= tmax and t2 <= tmax and t3 <= tmax)
        if not inside:
            fc = min(max(f, 0.0), 4.0 * tmax)
            q0, q1, q2, q3 = Ai[0] * fc, Ai[4] * fc, Ai[8] * fc, Ai[12] * fc
            r0 = Ai[1] * M0 + Ai[2] * M1
            r1 = Ai[5] * M0 + Ai[6] * M1
            r2 = Ai[9] * M0 + Ai[10] * M1
            r3 = Ai[13] * M0 + Ai[14] * M1
            s = _max_scale(q0, q1, q2, q3, r0, r1, r2, r3, tmax)
            q0, q1, q2, q3 = q0 + s * r0, q1 + s * r1, q2 + s * r2, q3 + s * r3
            y0, y1, y2, y3 = Ai[3] * M2, Ai[7] * M2, Ai[11] * M2, Ai[15] * M2
            s = _max_scale(q0, q1, q2, q3, y0, y1, y2, y3, tmax)
            t0 = min(max(q0 + s * y0, 0.0), tmax)
            t1 = min(max(q1 + s * y1, 0.0), tmax)
            t2 = min(max(q2 + s * y2, 0.0), tmax)
            t3 = min(max(q3 + s * y3, 0.0), tmax)
        o[0], o[1], o[2], o[3] = t0, t1, t2, t3
        o[29] = 0.0 if inside else 1.0
        if not bad:
            saturated[i] = not inside
            integral[i, 0], integral[i, 1], integral[i, 2] = i0, i1, i2
    return n_bad


def pack_params(mass: np.ndarray, inertia: np.ndarray, mgc: np.ndarray, a_inv: np.ndarray,
                max_thrust: np.ndarray) -> np.ndarray:
    """The kernel's per-UAV parameter rows (N, PARAM_WIDTH)."""
    n = len(mass)
    p = np.zeros((n, PARAM_WIDTH))
    p[:, P_MASS] = mass
    p[:, P_J] = np.asarray(inertia, float).reshape(n, 9)
    p[:, P_MGC] = mgc
    p[:, P_AINV] = np.asarray(a_inv, float).reshape(n, 16)
    p[:, P_TMAX] = max_thrust
    return p
