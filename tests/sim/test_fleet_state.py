"""The fleet's state read-out against MuJoCo's own conversions."""

from __future__ import annotations

import mujoco
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.sim import fleet_state as K


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2 ** 32 - 1))
def test_state_readout_equals_mujoco_conversions(seed) -> None:
    rng = np.random.default_rng(seed)
    n = 3
    qpos, qvel = rng.normal(size=7 * n + 2), rng.normal(size=6 * n + 2)
    qadr, vadr = np.arange(n) * 7, np.arange(n) * 6
    for a in qadr:
        qpos[a + 3: a + 7] /= np.linalg.norm(qpos[a + 3: a + 7])
    qpos[qadr[0] + 3: qadr[0] + 7] = (1.0, 0.0, 0.0, 0.0)  # the identity shortcut
    arm_q, arm_v = np.array([7 * n, -1, 7 * n + 1]), np.array([6 * n, -1, 6 * n + 1])
    out = np.empty((n, K.STATE_WIDTH))
    K.read_fleet(qpos, qvel, qadr, vadr, arm_q, arm_v, 0.2, 0.1, 0.3, out)
    for i in range(n):
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, qpos[qadr[i] + 3: qadr[i] + 7])
        np.testing.assert_allclose(out[i, K.S_ROT], mat, atol=1e-15)
        th = qpos[arm_q[i]] if arm_q[i] >= 0 else 0.2
        arm = np.array([-0.3 * np.sin(th), 0.0, -0.1 - 0.3 * np.cos(th)])
        np.testing.assert_allclose(out[i, K.S_NOZZLE], qpos[qadr[i]: qadr[i] + 3] + mat.reshape(3, 3) @ arm,
                                   atol=1e-14)
        assert out[i, K.S_ARM] == th and out[i, K.S_ARM_RATE] == (qvel[arm_v[i]] if arm_v[i] >= 0 else 0.0)
