"""The fleet's true state read out of MuJoCo's arrays: one named layout and one compiled call.

Why compiled: at the controller rate this runs once per tick; as numpy it was ~15 small array
operations and N calls of ``mju_quat2Mat``, more time than the controller itself.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: columns of the state block written by :func:`read_fleet` (one row per UAV)
S_POS, S_VEL, S_OMEGA, S_QUAT, S_ROT, S_ARM, S_ARM_RATE, S_NOZZLE = (
    slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 13), slice(13, 22), 22, 23, slice(24, 27))
STATE_WIDTH = 27


@njit("void(float64[:], float64[:], int64[:], int64[:], int64[:], int64[:], float64, float64, float64,"
      " float64[:, :])", cache=True, nogil=True)
def read_fleet(qpos, qvel, qadr, vadr, arm_q, arm_v, tilt, l_ex, l_g, out):  # noqa: ANN001, ANN201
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
