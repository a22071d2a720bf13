"""Compiled helpers of the fleet simulator, each one numba call for all UAVs: the fleet's state
out of MuJoCo's arrays and the reference rows out of the track pool (per tick), and the
geometric failure checks (:func:`aerial_print_env.sim.failures.detect_failures`).

Why: at the controller rate these run twice per environment step; as numpy they were ~15 small
array operations and N calls of ``mju_quat2Mat`` each, more time than the controller itself;
the failure checks were ~100-300 us of numpy per call.
Explicit signatures (one compilation, cached on disk with ``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..flight.kernel import lee_fleet
from .failure_codes import Failure
from .references import FLOW, REF_YAW

#: columns of the state block written by :func:`read_fleet`
S_POS, S_VEL, S_OMEGA, S_QUAT, S_ROT, S_ARM, S_ARM_RATE, S_NOZZLE = (
    slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 13), slice(13, 22), 22, 23, slice(24, 27))
STATE_WIDTH = 27
_POOL_YAW, _POOL_FLOW = REF_YAW, FLOW  # yaw and flow columns of a track-pool row (sim.references)


@njit("void(float64[:], float64[:], int64[:], int64[:], int64[:], int64[:], float64, float64, float64,"
      " float64[:, :])", cache=True, nogil=True)
def read_fleet(qpos, qvel, qadr, vadr, arm_q, arm_v, tilt, l_ex, l_g, out):
    """Per UAV: position, linear velocity (world), body rates, quaternion, rotation matrix
    (row-major, as ``mju_quat2Mat``), arm angle and rate (the tilt and 0 without a joint) and
    the nozzle position (body origin + R times the arm vector) into ``out`` (N, STATE_WIDTH)."""
    for i in range(qadr.shape[0]):
        a, v = qadr[i], vadr[i]
        o = out[i]
        for j in range(3):
            o[j] = qpos[a + j]
            o[3 + j] = qvel[v + j]
            o[6 + j] = qvel[v + 3 + j]
        q0, q1, q2, q3 = qpos[a + 3], qpos[a + 4], qpos[a + 5], qpos[a + 6]
        o[9], o[10], o[11], o[12] = q0, q1, q2, q3
        if q0 == 1.0 and q1 == 0.0 and q2 == 0.0 and q3 == 0.0:
            r0, r1, r2, r3, r4, r5, r6, r7, r8 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
        else:
            q00, q01, q02, q03 = q0 * q0, q0 * q1, q0 * q2, q0 * q3
            q11, q12, q13 = q1 * q1, q1 * q2, q1 * q3
            q22, q23, q33 = q2 * q2, q2 * q3, q3 * q3
            r0, r4, r8 = q00 + q11 - q22 - q33, q00 - q11 + q22 - q33, q00 - q11 - q22 + q33
            r1, r2 = 2.0 * (q12 - q03), 2.0 * (q13 + q02)
            r3, r5 = 2.0 * (q12 + q03), 2.0 * (q23 - q01)
            r6, r7 = 2.0 * (q13 - q02), 2.0 * (q23 + q01)
        o[13], o[14], o[15], o[16], o[17], o[18], o[19], o[20], o[21] = r0, r1, r2, r3, r4, r5, r6, r7, r8
        if arm_q[i] >= 0:
            th, rate = qpos[arm_q[i]], qvel[arm_v[i]]
        else:
            th, rate = tilt, 0.0
        o[22], o[23] = th, rate
        ax, az = -l_g * np.sin(th), -l_ex - l_g * np.cos(th)
        o[24] = o[0] + r0 * ax + r2 * az
        o[25] = o[1] + r3 * ax + r5 * az
        o[26] = o[2] + r6 * ax + r8 * az


@njit("void(float32[:, :], int64[:], int64[:], int64[:], int64, float64[:, :])", cache=True, nogil=True)
def gather_rows(data, offset, start_tick, length, tick, out):
    """Pool rows of every UAV at ``tick`` (clamped to its track) as float64 into ``out`` (N, width)."""
    for i in range(offset.shape[0]):
        k = min(max(tick - start_tick[i], 0), length[i] - 1)
        row = data[offset[i] + k]
        for j in range(row.shape[0]):
            out[i, j] = row[j]


@njit("void(float32[:, :], int64[:], int64[:], int64[:], int64, int64[:], int64, float64[:, :, :])",
      cache=True, nogil=True)
def gather_columns_ahead(data, offset, start_tick, length, tick, ahead, col, out):
    """Columns ``col:col+3`` of every UAV's pool row ``ahead`` ticks ahead (L,) into ``out`` (N, L, 3)."""
    for i in range(offset.shape[0]):
        for m in range(ahead.shape[0]):
            k = min(max(tick + ahead[m] - start_tick[i], 0), length[i] - 1)
            r = offset[i] + k
            for j in range(3):
                out[i, m, j] = data[r, col + j]


# the failure codes, as compile-time constants of the kernels (their one layout: sim.failure_codes)
_F_LEFT_SITE, _F_FLIP, _F_HIT_GROUND = int(Failure.LEFT_SITE), int(Failure.FLIP), int(Failure.HIT_GROUND)
_F_HIT_UAV, _F_HIT_PART, _F_NAN = int(Failure.HIT_UAV), int(Failure.HIT_PART), int(Failure.NAN_STATE)


@njit(cache=True)
def _occupied(occ, lo, voxel, x, y, z):
    i = math.floor((x - lo[0]) / voxel)
    j = math.floor((y - lo[1]) / voxel)
    k = math.floor((z - lo[2]) / voxel)
    if i < 0 or j < 0 or k < 0 or i >= occ.shape[0] or j >= occ.shape[1] or k >= occ.shape[2]:
        return False
    return occ[int(i), int(j), int(k)]


@njit("void(float64[:, :], float64[:, :, :], float64[:, :], boolean[:], float64[:, :], boolean, float64[:, :],"
      " float64[:], float64[:], float64, float64, float64, float64, float64, float64, float64,"
      " boolean[:, :, :], float64[:], float64, boolean, float64[:, :, :], int64[:])", cache=True, nogil=True)
def failure_codes(pos, rot, nozzle, active, nozzle_ref, has_ref, fixed, fixed_radius, arm_fraction,
                  arm_radius, exempt, site_radius, ceiling, cos_tilt, ground_penetration, ground_drop,
                  occ, lo, voxel, grid_any, centres, code):
    """The failure code of every UAV (see :func:`aerial_print_env.sim.failures.detect_failures`)
    into ``code`` (N,); ``centres`` (N, S, 3) is scratch for the collision spheres."""
    n, nf, na = pos.shape[0], fixed.shape[0], arm_fraction.shape[0]
    ns = nf + na
    ok = np.zeros(n, np.bool_)
    reach_arm = 0.0
    for u in range(n):
        code[u] = 0
        if not active[u]:
            continue
        finite = True
        for j in range(3):
            finite &= math.isfinite(pos[u, j]) and math.isfinite(nozzle[u, j])
            for k in range(3):
                finite &= math.isfinite(rot[u, j, k])
        if not finite:
            code[u] = _F_NAN
            continue
        ok[u] = True
        for s in range(nf):
            for j in range(3):
                centres[u, s, j] = pos[u, j] + (rot[u, j, 0] * fixed[s, 0] + rot[u, j, 1] * fixed[s, 1]
                                                + rot[u, j, 2] * fixed[s, 2])
        for s in range(na):
            for j in range(3):
                centres[u, nf + s, j] = pos[u, j] + arm_fraction[s] * (nozzle[u, j] - pos[u, j])
        d0, d1, d2 = nozzle[u, 0] - pos[u, 0], nozzle[u, 1] - pos[u, 1], nozzle[u, 2] - pos[u, 2]
        reach_arm = max(reach_arm, math.sqrt(d0 * d0 + d1 * d1 + d2 * d2))
    body_reach = 0.0
    for s in range(nf):
        r = math.sqrt(fixed[s, 0] ** 2 + fixed[s, 1] ** 2 + fixed[s, 2] ** 2) + fixed_radius[s]
        body_reach = max(body_reach, r)
    reach = 2.0 * (body_reach + reach_arm + arm_radius)
    hit_uav = np.zeros(n, np.bool_)
    for a in range(n):
        if not ok[a]:
            continue
        for b in range(a + 1, n):
            if not ok[b]:
                continue
            dx, dy, dz = pos[a, 0] - pos[b, 0], pos[a, 1] - pos[b, 1], pos[a, 2] - pos[b, 2]
            if not math.sqrt(dx * dx + dy * dy + dz * dz) < reach:
                continue
            touch = False
            for s in range(ns):
                ra = fixed_radius[s] if s < nf else arm_radius
                for t in range(ns):
                    rb = fixed_radius[t] if t < nf else arm_radius
                    ex = centres[a, s, 0] - centres[b, t, 0]
                    ey = centres[a, s, 1] - centres[b, t, 1]
                    ez = centres[a, s, 2] - centres[b, t, 2]
                    if math.sqrt(ex * ex + ey * ey + ez * ez) < ra + rb:
                        touch = True
            if touch:
                hit_uav[a] = True
                hit_uav[b] = True
    span = reach_arm + 1.0
    for u in range(n):
        if not ok[u]:
            continue
        p0, p1, p2 = pos[u, 0], pos[u, 1], pos[u, 2]
        if p0 * p0 + p1 * p1 > site_radius * site_radius or p2 > ceiling:
            code[u] = _F_LEFT_SITE
            continue
        if rot[u, 2, 2] < cos_tilt:
            code[u] = _F_FLIP
            continue
        low = np.inf
        for s in range(ns - 1):
            r = fixed_radius[s] if s < nf else arm_radius
            low = min(low, centres[u, s, 2] - r)
        zz = nozzle[u, 2]
        down = low < -ground_penetration or zz < -ground_penetration
        if has_ref:
            down = down or (zz < ground_penetration and nozzle_ref[u, 2] - zz > ground_drop)
        if down:
            code[u] = _F_HIT_GROUND
            continue
        if hit_uav[u]:
            code[u] = _F_HIT_UAV
            continue
        if not grid_any:
            continue
        close = True
        for j in range(3):
            hi = lo[j] + voxel * occ.shape[j]
            close &= pos[u, j] > lo[j] - span and pos[u, j] < hi + span
        if not close:
            continue
        hit = False
        for s in range(ns):
            r = fixed_radius[s] if s < nf else arm_radius
            c0, c1, c2 = centres[u, s, 0], centres[u, s, 1], centres[u, s, 2]
            e0, e1, e2 = c0 - nozzle[u, 0], c1 - nozzle[u, 1], c2 - nozzle[u, 2]
            if not math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) > exempt + r:
                continue
            if (_occupied(occ, lo, voxel, c0, c1, c2) or _occupied(occ, lo, voxel, c0 + r, c1, c2)
                    or _occupied(occ, lo, voxel, c0 - r, c1, c2) or _occupied(occ, lo, voxel, c0, c1 + r, c2)
                    or _occupied(occ, lo, voxel, c0, c1 - r, c2) or _occupied(occ, lo, voxel, c0, c1, c2 + r)
                    or _occupied(occ, lo, voxel, c0, c1, c2 - r)):
                hit = True
                break
        if hit:
            code[u] = _F_HIT_PART


@njit("void(float64[:, :], float64[:, :], float64, float64[:, :])", cache=True, nogil=True)
def quadratic_drag(wind, vel, k, out):
    """Drag k |w - v| (w - v) on each UAV into ``out`` (N, 3); ``wind`` is (N, 3) or (1, 3) (shared)."""
    shared = wind.shape[0] == 1
    for i in range(vel.shape[0]):
        w = 0 if shared else i
        r0, r1, r2 = wind[w, 0] - vel[i, 0], wind[w, 1] - vel[i, 1], wind[w, 2] - vel[i, 2]
        s = k * math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        out[i, 0], out[i, 1], out[i, 2] = s * r0, s * r1, s * r2


@njit("void(float64[:, :], float64[:, :], float64[:, :], float64[:, :, :], float64[:, :], float64[:], float64[:],"
      " float64[:, :], int64, int64, int64, int64, float64[:, :, :], float64, float64[:], float64[:],"
      " float64[:, :])", cache=True, nogil=True)
def observation_block(nozzle, pos, vel, rot, omega, arm_angle, arm_rate, rows, c_nozzle, c_body, c_body_vel,
                      c_extruding, ahead, tilt, material, capacity, out):
    """Every UAV's observation vector (the layout of :mod:`aerial_print_env.envs.common`, float64)
    into ``out`` (N, 28 + 3 L): world-frame differences rotated into the body frame (R^T v)."""
    n, L = pos.shape[0], ahead.shape[1]
    w = np.empty((4 + L, 3))
    for i in range(n):
        for j in range(3):
            w[0, j] = nozzle[i, j] - rows[i, c_nozzle + j]
            w[1, j] = pos[i, j] - rows[i, c_body + j]
            w[2, j] = vel[i, j]
            w[3, j] = vel[i, j] - rows[i, c_body_vel + j]
            for m in range(L):
                w[4 + m, j] = ahead[i, m, j] - nozzle[i, j]
        o = out[i]
        for k in range(4 + L):
            col = 3 * k if k < 4 else 26 + 3 * (k - 4)
            for j in range(3):
                o[col + j] = (rot[i, 0, j] * w[k, 0] + rot[i, 1, j] * w[k, 1]) + rot[i, 2, j] * w[k, 2]
        for j in range(3):
            for k in range(3):
                o[12 + 3 * j + k] = rot[i, j, k]
            o[21 + j] = omega[i, j]
        o[24] = arm_angle[i] - tilt
        o[25] = arm_rate[i]
        o[26 + 3 * L] = 1.0 if rows[i, c_extruding] > 0.5 else 0.0
        o[27 + 3 * L] = material[i] / capacity[i]


_TICK_SIGNATURE = (
    "int64(float32[:, :], int64[:], int64[:], int64[:], int64, float64[:, :], float64[:, :], boolean,"
    " float64[:, :], float64[:, :], float64[:, :, :], float64[:, :], float64[:, :], float64[:], float64[:, :],"
    " boolean[:], float64[:, :], float64[:, :], boolean[:], float64[:], int64[:, :], boolean, float64[:, :],"
    " float64[:, :], float64, boolean[:], float64[:, :], int64[:], float64[:], float64[:], int64[:], float64[:],"
    " int64[:], int64[:], int64[:], float64, boolean[:], float64[:], float64[:, :], int64, float64)")


@njit(_TICK_SIGNATURE, cache=True, nogil=True)
def control_tick(pool, offset, start_tick, length, tick, residual_acc, residual_pos, has_residual,
                 pos, vel, rot, omega, P, gains, integral, saturated, out, rows, alive, ctrl, ctrl_idx,
                 drag, wind, true_vel, k_drag, pinned, xfrc, body_idx, qpos, qvel, pin_q, pin_val, pin_v,
                 pin_arm_q, pin_arm_v, tilt, printing, material, vol, k_tick, dt):
    """One controller tick of the fleet simulator: every UAV's pool row at ``tick`` into ``rows``
    (float64), plus the residuals on the position setpoint and the acceleration; the SE(3) law
    (:func:`aerial_print_env.flight.kernel.lee_fleet`, its packed output into ``out``) on the
    measured state; the rotor thrusts into MuJoCo's ``ctrl`` (zero for UAVs not ``alive``); and,
    with ``drag``, the quadratic air drag on the true velocity into ``xfrc`` (zero for ``pinned``
    UAVs; a docked, pinned UAV keeps its last rotor command so that MuJoCo can let it sleep); last,
    the pinned UAVs held: ``qpos[pin_q] = pin_val``, ``qvel[pin_v] = 0``, the arm
    joints ``pin_arm_q``/``pin_arm_v`` at ``tilt`` and at rest; and the material each ``printing``
    UAV extrudes in this tick, ``vol[k_tick]``: the reference flow times ``dt``, at most what is left
    of ``material`` after the earlier ticks of the step. Returns the number of UAVs whose law gave
    a non-finite result (their thrust is zero)."""
    n = offset.shape[0]
    for i in range(n):
        k = min(max(tick - start_tick[i], 0), length[i] - 1)
        src = pool[offset[i] + k]
        for j in range(src.shape[0]):
            rows[i, j] = src[j]
        if has_residual:
            for j in range(3):
                rows[i, j] = rows[i, j] + residual_pos[i, j]
                rows[i, 6 + j] = rows[i, 6 + j] + residual_acc[i, j]
    bad = lee_fleet(pos, vel, rot, omega, rows[:, 0:3], rows[:, 3:6], rows[:, 6:9], rows[:, _POOL_YAW],
                    rows[:, 15:18], rows[:, 18:21], P, gains, integral, saturated, out)
    for i in range(n):
        if pinned[i] and alive[i]:
            continue  # a docked UAV keeps its last command: a changing ctrl would wake it in MuJoCo
        for r in range(4):
            ctrl[ctrl_idx[i, r]] = out[i, r] if alive[i] else 0.0
    if drag:
        f = np.empty((n, 3))
        quadratic_drag(wind, true_vel, k_drag, f)
        for i in range(n):
            for j in range(3):
                xfrc[body_idx[i], j] = 0.0 if pinned[i] else f[i, j]
    for j in range(pin_q.shape[0]):
        qpos[pin_q[j]] = pin_val[j]
    for j in range(pin_v.shape[0]):
        qvel[pin_v[j]] = 0.0
    for j in range(pin_arm_q.shape[0]):
        qpos[pin_arm_q[j]] = tilt
        qvel[pin_arm_v[j]] = 0.0
    for i in range(printing.shape[0]):
        if printing[i]:
            used = 0.0
            for kk in range(vol.shape[0]):
                used += vol[kk, i]
            vol[k_tick, i] = min(rows[i, _POOL_FLOW] * dt, max(material[i] - used, 0.0))
    return bad


@njit("boolean(float64[:], float64[:])", cache=True, nogil=True)
def all_finite(a, b):
    """Whether every value of both arrays is finite (MuJoCo's qpos and qvel, once per step)."""
    for x in a:
        if not math.isfinite(x):
            return False
    for x in b:
        if not math.isfinite(x):
            return False
    return True


@njit("int64(int64[:], int64[:], int64, int64, int64, boolean[:, :])", cache=True, nogil=True)
def step_masks(phase, failure, docked, finished, printing, out):
    """Per UAV, into ``out`` (4, N): alive (no failure), held (docked or finished), pinned (held or
    failed), printing and alive. Returns bit flags: 1 any pinned, 2 any printing."""
    flags = 0
    for i in range(phase.shape[0]):
        alive = failure[i] == 0
        held = phase[i] == docked or phase[i] == finished
        out[0, i], out[1, i], out[2, i] = alive, held, held or not alive
        out[3, i] = phase[i] == printing and alive
        if out[2, i]:
            flags |= 1
        if out[3, i]:
            flags |= 2
    return flags


@njit("Tuple((float64[:, :], float64[:], float64[:], int64[:], int64[:], float64[:], float64[:], float64[:],"
      " float64[:, :], float64[:], int64[:], float64[:], boolean[:]))(float64[:, :, :], float64[:, :], int64[:, :],"
      " float64[:, :], float64, float64, float64, float64[:], float64[:], float64[:, :], float64[:], int64[:],"
      " float64[:])", cache=True, nogil=True)
def lay_beads(positions, extruded, chunk, ref, t0, dt, spacing, arc, pending, last_pos, last_time,
              last_chunk, last_ref):
    """The beads of K ticks for N UAVs (:meth:`aerial_print_env.sim.deposition.Deposition.deposit`):
    a bead every ``spacing`` m of extruding arc length, located by linear interpolation within its
    tick, its volume the material that flowed since the previous bead, its reference ``ref`` (K, N:
    where the reference was along the extrusion path, :data:`~aerial_print_env.sim.references.PATH_S`)
    interpolated like its centre; then, for the UAVs whose extruder stopped, one bead with the
    pending material where extrusion ended. Returns the new beads (centre, volume, time, chunk,
    uav, ref; by UAV, then in order), and the new arc, pending material, last extrusion position,
    time, chunk and reference, and extruder state per UAV. The same
    arithmetic, in the same order, as the vectorised numpy formulation it replaced."""
    k, n = extruded.shape
    seg = np.zeros((k, n))
    cum_arc = np.empty((k, n))
    cum_vol = np.empty((k, n))
    for i in range(n):
        c, v = 0.0, 0.0
        for t in range(k):
            if extruded[t, i] > 0:
                d0 = positions[t + 1, i, 0] - positions[t, i, 0]
                d1 = positions[t + 1, i, 1] - positions[t, i, 1]
                d2 = positions[t + 1, i, 2] - positions[t, i, 2]
                seg[t, i] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            c += seg[t, i]
            v += extruded[t, i]
            cum_arc[t, i] = arc[i] + c
            cum_vol[t, i] = v
    first = np.empty(n, np.int64)
    counts = np.empty(n, np.int64)
    total = 0
    span = -np.inf
    for i in range(n):
        first[i], counts[i] = 0, 0
        if math.isfinite(arc[i]) and math.isfinite(cum_arc[k - 1, i]):  # a non-finite path lays nothing
            first[i] = np.int64(math.floor(arc[i] / spacing)) + 1
            counts[i] = max(np.int64(math.floor(cum_arc[k - 1, i] / spacing)) - first[i] + 1, 0)
            span = max(span, cum_arc[k - 1, i])
        total += counts[i]
    span = span + spacing + 1.0
    stopped = np.zeros(n, np.bool_)
    new_pending = np.empty(n)
    for i in range(n):
        new_pending[i] = pending[i] + cum_vol[k - 1, i]
    m = 0
    centre = np.empty((total + n, 3))
    volume = np.empty(total + n)
    when = np.empty(total + n)
    bead_chunk = np.empty(total + n, np.int64)
    bead_uav = np.empty(total + n, np.int64)
    bead_ref = np.empty(total + n)
    for i in range(n):
        prev = 0.0
        vol_abs = 0.0
        for b in range(counts[i]):
            a = (first[i] + b) * spacing
            key = a + span * i
            t = 0  # first tick whose (keyed) cumulative arc reaches the bead's
            while t < k and cum_arc[t, i] + span * i < key:
                t += 1
            t = min(t, k - 1)
            seg_b = seg[t, i]
            before = cum_arc[t, i] - seg_b
            frac = min(max((a - before) / (seg_b if seg_b > 0 else 1.0), 0.0), 1.0)
            for j in range(3):
                centre[m, j] = positions[t, i, j] + frac * (positions[t + 1, i, j] - positions[t, i, j])
            vol_before = cum_vol[t - 1, i] if t > 0 else 0.0
            vol_abs = pending[i] + vol_before + frac * extruded[t, i]
            volume[m] = vol_abs - prev
            prev = vol_abs
            when[m] = t0 + (t + frac) * dt
            # ref[t] is the reference at the start of tick t: carry it on over the tick at its rate
            r0 = ref[t - 1, i] if t > 0 else last_ref[i]
            rate = ref[t, i] - r0 if math.isfinite(r0) and abs(ref[t, i] - r0) < spacing else 0.0
            bead_ref[m] = ref[t, i] + frac * rate
            bead_chunk[m] = chunk[t, i]
            bead_uav[m] = i
            m += 1
        if counts[i] > 0:
            new_pending[i] = pending[i] + cum_vol[k - 1, i] - vol_abs
    new_arc = cum_arc[k - 1].copy()
    lp, lt, lc, lr = last_pos.copy(), last_time.copy(), last_chunk.copy(), last_ref.copy()
    extruding = np.empty(n, np.bool_)
    for i in range(n):
        last_on = -1
        for t in range(k):
            if extruded[t, i] > 0:
                last_on = t
        if last_on >= 0:
            for j in range(3):
                lp[i, j] = positions[last_on + 1, i, j]
            lt[i] = t0 + (last_on + 1) * dt
            lc[i] = chunk[last_on, i]
        if k > 0:
            lr[i] = ref[k - 1, i]
        extruding[i] = extruded[k - 1, i] > 0
        stopped[i] = not extruding[i] and new_pending[i] > 0
    for i in range(n):  # flush the extruders that stopped: one bead with what is pending
        if stopped[i]:
            for j in range(3):
                centre[m, j] = lp[i, j]
            volume[m], when[m], bead_chunk[m], bead_uav[m], bead_ref[m] = new_pending[i], lt[i], lc[i], i, lr[i]
            new_pending[i] = 0.0
            m += 1
    return (centre[:m], volume[:m], when[:m], bead_chunk[:m], bead_uav[:m], bead_ref[:m], new_arc, new_pending, lp,
            lt, lc, lr, extruding)


@njit("int64(float64[:], float64[:], float64, float64, float64[:, :], float64[:], float64[:, :], int64[:],"
      " float64[:], float64, float64[:])", cache=True, nogil=True)
def tank_masses(material, capacity, empty, density, inertia_per_kg, body_mass, body_inertia, tank_body, last,
                fraction, mass):
    """Tank masses (empty + density * material, at least 1e-6 kg) into ``mass`` and into the
    model's ``body_mass``/``body_inertia`` rows of the tank bodies. Returns -1 (nothing written)
    when a material is non-finite, below 0 or above its capacity; 1 when some tank changed by
    more than ``fraction`` of its ``last`` mass (derived constants need refreshing); else 0."""
    n = material.shape[0]
    for i in range(n):
        x = material[i]
        if not math.isfinite(x) or x < -1e-12 or x - capacity[i] * (1 + 1e-9) > 0:
            return -1
    changed = 0
    for i in range(n):
        m = max(empty + density * max(material[i], 0.0), 1e-6)
        mass[i] = m
        b = tank_body[i]
        body_mass[b] = m
        for j in range(3):
            body_inertia[b, j] = m * inertia_per_kg[i, j]
        if abs(m - last[i]) - fraction * last[i] > 0:
            changed = 1
    return changed


M_POS, M_VEL, M_ROT, M_OMEGA, M_ARM, M_NOZZLE = slice(0, 3), slice(3, 6), slice(6, 15), slice(15, 18), 18, slice(19, 22)
MEASURED_WIDTH = 22


@njit("void(float64[:, :], float64[:, :], float64[:, :, :], float64[:, :], float64[:], float64[:, :], float64, float64,"
      " float64[:, :])", cache=True, nogil=True)
def noisy_state(pos, vel, rot, omega, arm, z, l_ex, l_g, out):
    """The measured state from the true one and the scaled noise ``z`` (N, 13): position + z[0:3],
    velocity + z[3:6], R dR with dR the rotation of the vector z[6:9] (Rodrigues), body rates
    + z[9:12], arm angle + z[12], and the nozzle those give (p + R r(theta)); into ``out``
    (N, MEASURED_WIDTH), columns ``M_*``."""
    for i in range(pos.shape[0]):
        for j in range(3):
            out[i, j] = pos[i, j] + z[i, j]
            out[i, 3 + j] = vel[i, j] + z[i, 3 + j]
            out[i, 15 + j] = omega[i, j] + z[i, 9 + j]
        vx, vy, vz = z[i, 6], z[i, 7], z[i, 8]
        theta = math.sqrt(vx * vx + vy * vy + vz * vz)
        d = np.eye(3)
        if theta > 1e-12:
            kx, ky, kz = vx / theta, vy / theta, vz / theta
            s, c = math.sin(theta), 1.0 - math.cos(theta)
            k = np.array([[0.0, -kz, ky], [kz, 0.0, -kx], [-ky, kx, 0.0]])
            d = d + s * k + c * (k @ k)
        for r in range(3):
            for col in range(3):
                out[i, 6 + 3 * r + col] = rot[i, r, 0] * d[0, col] + rot[i, r, 1] * d[1, col] + rot[i, r, 2] * d[2, col]
        a = arm[i] + z[i, 12]
        out[i, 18] = a
        ax, az = -l_g * math.sin(a), -l_ex - l_g * math.cos(a)
        for r in range(3):
            out[i, 19 + r] = out[i, r] + out[i, 6 + 3 * r] * ax + out[i, 6 + 3 * r + 2] * az
