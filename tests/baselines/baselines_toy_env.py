"""A tiny print-like env for testing the baselines without the simulator.

A point nozzle tracks a straight bead under a constant push; the action (a residual in [-1, 1])
can cancel the push. Its final info carries ``episode_metrics`` shaped like the real env's.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np


class ToyPrintEnv(gym.Env):
    """Keep x at 0 against a seeded constant push; 20 steps; RMS of x is the 'bead deviation'."""

    metadata = {"render_modes": []}

    def __init__(self, push: float = 0.5, horizon: int = 20, config: str | None = None,
                 overrides: dict | None = None) -> None:
        self.push = float(push)
        self.gain = float(((overrides or {}).get("flight") or {}).get("ki", 0.0))
        self.horizon = horizon
        self.observation_space = gym.spaces.Box(-10.0, 10.0, (2,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.bias = self.push * (1.0 + 0.2 * self.np_random.standard_normal())
        self.x, self.integral, self.t, self.devs = 0.0, 0.0, 0, []
        return self._obs(), {}

    def _obs(self):
        return np.array([self.x, self.bias], dtype=np.float32)

    def step(self, action):
        a = float(np.clip(np.asarray(action, dtype=float).reshape(-1)[0], -1.0, 1.0))
        self.integral += self.x
        self.x = 0.5 * self.x + 0.1 * self.bias - 0.1 * a - 0.05 * self.gain * self.integral
        self.t += 1
        self.devs.append(abs(self.x))
        reward = -abs(self.x) * 10.0
        truncated = self.t >= self.horizon
        info = {}
        if truncated:
            d = np.asarray(self.devs) * 1e3
            info["metrics"] = {
                "rms_mm": float(np.sqrt(np.mean(d**2))), "max_mm": float(d.max()),
                "shape_rms_mm": float(np.sqrt(np.mean(d**2))), "p95_mm": float(np.quantile(d, 0.95)),
                "within_1mm": float(np.mean(d <= 1.0)), "within_2p5mm": float(np.mean(d <= 2.5)),
                "extrusion_error": 0.0, "unsupported": 0.0,
                "coverage": float(np.mean(d < 30.0)), "precision": float(np.mean(d < 20.0)),
                "material_used_l": 0.1, "material_ratio": 1.0, "print_time_s": float(self.t),
            }
        return self._obs(), reward, False, truncated, info


gym.register("ToyPrint-v0", entry_point=ToyPrintEnv)
