"""The tool-axis score of the fleet simulator, compiled: the flown against the planned tool axis.

Why compiled: it runs once per policy step for the UAVs extruding; as numpy (``tool_axis``,
``np.cross``, ``np.linalg.norm``, ``np.einsum``, ``np.arctan2`` on a handful of rows) it cost more
than a controller tick. The arithmetic is the numpy formulation's
(:func:`aerial_print_env.flight.kinematics.tool_axis` and
:func:`aerial_print_env.flight.arm.axis_angle_deg`), operation for operation, so that the scores
are the same to the bit; ``tests/sim/test_axis_score.py`` checks it.
"""

from __future__ import annotations

import math

from numba import njit

_RAD_TO_DEG = 180.0 / math.pi  # np.degrees' factor


@njit("void(boolean[:], float64[:, :], float64[:, :, :], float64[:], int64, int64, float64[:], int64[:],"
      " float64[:])", cache=True, nogil=True)
def score_axis(printing, rows, rot, arm_angle, c_extruding, c_axis, axis_sq, axis_count, axis_max):  # noqa: ANN001, ANN201
    """For every UAV printing whose reference row extrudes (``rows[i, c_extruding] > 0.5``): the
    angle (deg) between its flown tool axis, R (sin th, 0, cos th) with th its arm angle, and the
    row's planned axis (columns ``c_axis:c_axis+3``, normalised), added to its sum of squares
    ``axis_sq``, its sample count ``axis_count`` and its largest ``axis_max``."""
    for i in range(printing.shape[0]):
        if not (printing[i] and rows[i, c_extruding] > 0.5):
            continue
        s, c = math.sin(arm_angle[i]), math.cos(arm_angle[i])
        f0 = (rot[i, 0, 0] * s + rot[i, 0, 1] * 0.0) + rot[i, 0, 2] * c
        f1 = (rot[i, 1, 0] * s + rot[i, 1, 1] * 0.0) + rot[i, 1, 2] * c
        f2 = (rot[i, 2, 0] * s + rot[i, 2, 1] * 0.0) + rot[i, 2, 2] * c
        p0, p1, p2 = rows[i, c_axis], rows[i, c_axis + 1], rows[i, c_axis + 2]
        norm = math.sqrt((p0 * p0 + p1 * p1) + p2 * p2)  # np.linalg.norm's order
        p0, p1, p2 = p0 / norm, p1 / norm, p2 / norm
        x0, x1, x2 = f1 * p2 - f2 * p1, f2 * p0 - f0 * p2, f0 * p1 - f1 * p0  # np.cross
        sine = math.sqrt((x0 * x0 + x1 * x1) + x2 * x2)
        cosine = (f0 * p0 + f2 * p2) + f1 * p1  # the order np.einsum sums a 3-vector in
        err = math.atan2(sine, cosine) * _RAD_TO_DEG
        axis_sq[i] += err * err  # numpy's err ** 2
        axis_count[i] += 1
        top = axis_max[i]
        if not math.isnan(top) and (math.isnan(err) or err > top):  # np.maximum: NaN wins
            axis_max[i] = err
