"""The compiled tool-axis score reproduces the numpy formulation it replaced: the counts exactly, the
angles to the last bit or two (numpy's SIMD math, chosen per processor, may round an ulp apart from
the compiled loop's: bit for bit on one machine, 1 ulp apart on another)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from aerial_print_env.flight.arm import axis_angle_deg
from aerial_print_env.flight.kinematics import tool_axis
from aerial_print_env.sim.axis_score import score_axis
from aerial_print_env.sim.references import EXTRUDING, TOOL_AXIS, WIDTH


def numpy_score(printing, rows, rot, arm_angle, axis_sq, axis_count, axis_max) -> None:
    """The numpy ``FleetSim._score_axis`` the kernel replaced."""
    on = printing & (rows[:, EXTRUDING] > 0.5)
    if not on.any():
        return
    flown = tool_axis(rot[on], arm_angle[on])
    planned = rows[on][:, TOOL_AXIS]
    err = axis_angle_deg(flown, planned / np.linalg.norm(planned, axis=1, keepdims=True))
    axis_sq[on] += err ** 2
    axis_count[on] += 1
    axis_max[on] = np.maximum(axis_max[on], err)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2 ** 32 - 1), st.integers(1, 12))
def test_the_compiled_score_equals_the_numpy_one(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    sums = [np.zeros(n), np.zeros(n, np.int64), np.zeros(n)]
    ref = [a.copy() for a in sums]
    for _ in range(5):
        rows = rng.normal(size=(n, WIDTH))
        rows[:, EXTRUDING] = rng.random(n) < 0.7
        if rng.random() < 0.3:  # planned axes straight up, and level UAVs: the exact cases
            rows[:, TOOL_AXIS] = [0.0, 0.0, 1.0]
        rot = Rotation.random(n, random_state=int(rng.integers(2 ** 31))).as_matrix()
        rot[rng.random(n) < 0.2] = np.eye(3)
        arm = rng.uniform(-1.2, 1.2, n)
        printing = rng.random(n) < 0.8
        score_axis(printing, rows, rot, arm, EXTRUDING, TOOL_AXIS.start, *sums)
        numpy_score(printing, rows, rot, arm, *ref)
        np.testing.assert_array_equal(sums[1], ref[1])
        for fast, slow in (sums[0], ref[0]), (sums[2], ref[2]):
            np.testing.assert_allclose(fast, slow, rtol=4e-15, atol=0.0)
