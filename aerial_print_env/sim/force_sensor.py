"""An ideal force sensor: the external force the last controller tick applied to each UAV, per kg.

What an accelerometer on the vehicle would give, one tick late, were the rotors' thrust and the
vehicle's mass known exactly: the wind's and the drag's loads on the body and on the arm body (and
the other UAVs' downwash), as MuJoCo's ``xfrc_applied`` holds them after the tick, over the whole
vehicle's mass (body, tank with the material left, arm). It is exact in every scenario (no sensor
noise: an upper bound on what a real accelerometer and thrust model give). The observation's
``disturbance`` field (``env.observe_disturbance``) shows it in the body frame.
"""

from __future__ import annotations

import mujoco
import numpy as np


def vehicle_masses(model: mujoco.MjModel, body: np.ndarray) -> np.ndarray:
    """Each UAV's whole mass (N,) kg: its tree's, from the root of its body ``body`` (N,)."""
    return np.asarray(model.body_subtreemass[model.body_rootid[np.asarray(body, np.int64)]], float)


def external_acceleration(model: mujoco.MjModel, data: mujoco.MjData, body: np.ndarray, arm_body: np.ndarray
                          ) -> np.ndarray:
    """The external force of the last tick on each UAV's body plus arm body, over its mass (N, 3),
    m/s^2, world frame."""
    x = data.xfrc_applied
    force = x[body, :3] + x[arm_body, :3]
    return force / vehicle_masses(model, body)[:, None]
