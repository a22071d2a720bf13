"""An SB3 ``VecEnv`` over the batched vector env: N sub-envs of one MuJoCo world as N VecEnv slots.

The batched env (:class:`~aerial_print_env.envs.vector.AerialPrintVectorEnv`) autoresets in the
same step, as SB3 expects: an ended slot's last observation goes to
``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` says whether the time
cap ended it. Episode returns for SB3's logger come from ``VecMonitor`` (:func:`make_batched_vec_env`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv


class BatchedVecEnv(VecEnv):
    """SB3 view of one Gymnasium ``VectorEnv`` with ``AutoresetMode.SAME_STEP``."""

    def __init__(self, venv: Any) -> None:
        from gymnasium.vector import AutoresetMode

        mode = venv.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ValueError(f"BatchedVecEnv needs a vector env that autoresets in the same step, got {mode!r}")
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seed = self._seeds[0] if self._seeds and self._seeds[0] is not None else None
        obs, _ = self.venv.reset(seed=seed)
        self._reset_seeds()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        obs, reward, terminated, truncated, info = self.venv.step(self._actions)
        done = terminated | truncated
        infos = [_unbatch(info, i) for i in range(self.num_envs)]
        for i in np.flatnonzero(done):
            final = _unbatch(info["final_info"], i) if "final_info" in info else {}
            final["terminal_observation"] = info["final_obs"][i]
            final["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            infos[i] = final
        return obs, reward.astype(np.float32), done, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self.venv.envs[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        for i in self._get_indices(indices):
            setattr(self.venv.envs[i], attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> list[Any]:
        return [getattr(self.venv.envs[i], method_name)(*args, **kwargs) for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def render(self, mode: str | None = None) -> np.ndarray | None:
        return self.venv.render()


def _unbatch(info: dict, i: int) -> dict:
    """Sub-env ``i``'s entries of a batched Gymnasium info dict (keys it has, per the ``_key`` masks)."""
    out = {}
    for key, value in info.items():
        if key.startswith("_") or key in ("final_obs", "final_info"):
            continue
        mask = info.get("_" + key)
        if mask is not None and not mask[i]:
            continue
        out[key] = _unbatch(value, i) if isinstance(value, dict) else value[i]
    return out


def make_batched_vec_env(kwargs: dict[str, Any], num_envs: int, seed: int, env_id: str = "AerialPrint-v0") -> Any:
    """A monitored SB3 VecEnv of one batched env of ``num_envs`` sub-envs (seeds ``seed + i``)."""
    import gymnasium as gym
    from stable_baselines3.common.vec_env import VecMonitor

    import aerial_print_env.envs  # noqa: F401  (registers AerialPrint-v0)

    venv = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    out = VecMonitor(BatchedVecEnv(venv))
    out.seed(seed)
    return out
