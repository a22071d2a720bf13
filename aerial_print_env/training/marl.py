"""Parameter sharing on a PettingZoo ParallelEnv: every agent of every copy is one slot of an SB3 VecEnv.

One policy acts for all UAVs, as SuperSuit's ``pettingzoo_env_to_vec_env_v1`` +
``concat_vec_envs_v1`` would do (SuperSuit is not a dependency: this adapter is the few lines it
needs). Slot ``k * n_agents + j`` is agent ``j`` of copy ``k``. An agent that terminates reports
``done`` once with its ``terminal_observation``; until its copy resets it then sees zero
observations and zero reward ("black death", as SuperSuit's wrapper of that name), and when the
copy resets every slot of it starts a new episode. Copies run in this process, one after the other.
"""

from __future__ import annotations

import time
from typing import Any, Callable, Sequence

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

ParallelFactory = Callable[[], Any]


class SharedPolicyVecEnv(VecEnv):
    """An SB3 VecEnv over ``n`` copies of a ParallelEnv whose agents share one policy."""

    def __init__(self, factories: Sequence[ParallelFactory]) -> None:
        if not factories:
            raise ValueError("SharedPolicyVecEnv needs at least one ParallelEnv factory, got none")
        self.envs = [f() for f in factories]
        first = self.envs[0]
        self.agents = list(first.possible_agents)
        obs_space = first.observation_space(self.agents[0])
        act_space = first.action_space(self.agents[0])
        for env in self.envs:
            for a in env.possible_agents:
                if env.observation_space(a) != obs_space or env.action_space(a) != act_space:
                    raise ValueError(f"agent {a!r} has other spaces than {self.agents[0]!r}: "
                                     "parameter sharing needs identical spaces")
            if list(env.possible_agents) != self.agents:
                raise ValueError("every copy must have the same agents")
        self.n_agents = len(self.agents)
        super().__init__(len(self.envs) * self.n_agents, obs_space, act_space)
        shape = (self.num_envs, *obs_space.shape)
        self._obs = np.zeros(shape, dtype=obs_space.dtype)
        self._alive = np.zeros(self.num_envs, dtype=bool)
        self._ret = np.zeros(self.num_envs)
        self._len = np.zeros(self.num_envs, dtype=np.int64)
        self._t0 = time.perf_counter()
        self._actions: np.ndarray | None = None
        self._first_reset = True

    def _slot(self, k: int, agent: str) -> int:
        return k * self.n_agents + self.agents.index(agent)

    def _reset_copy(self, k: int, seed: int | None) -> None:
        obs, _ = self.envs[k].reset(seed=seed)
        lo = k * self.n_agents
        self._obs[lo:lo + self.n_agents] = 0
        self._alive[lo:lo + self.n_agents] = False
        self._ret[lo:lo + self.n_agents] = 0.0
        self._len[lo:lo + self.n_agents] = 0
        for agent, o in obs.items():
            i = self._slot(k, agent)
            self._obs[i] = o
            self._alive[i] = True

    def reset(self) -> np.ndarray:
        for k in range(len(self.envs)):
            seed = self._seeds[k * self.n_agents] if self._seeds else None
            self._reset_copy(k, seed)
        self._reset_seeds()
        return self._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        assert self._actions is not None, "step_async first"
        rewards = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict] = [{} for _ in range(self.num_envs)]
        for k, env in enumerate(self.envs):
            live = [a for a in env.agents]
            acts = {a: self._actions[self._slot(k, a)] for a in live}
            obs, rew, term, trunc, info = env.step(acts)
            for a in live:
                i = self._slot(k, a)
                rewards[i] = float(rew.get(a, 0.0))
                self._ret[i] += rewards[i]
                self._len[i] += 1
                infos[i] = dict(info.get(a, {}))
                if a in obs:
                    self._obs[i] = obs[a]
                if term.get(a, False) or trunc.get(a, False):
                    self._finish(i, infos[i], truncated=bool(trunc.get(a, False)) and not term.get(a, False))
                    dones[i] = True
            if not env.agents:
                lo = k * self.n_agents
                for i in range(lo, lo + self.n_agents):
                    if not dones[i]:  # dead earlier: end its black-death stretch too
                        infos[i] = {"terminal_observation": np.zeros_like(self._obs[i]),
                                    "TimeLimit.truncated": True}
                        dones[i] = True
                self._reset_copy(k, None)
        return self._obs.copy(), rewards, dones, infos

    def _finish(self, i: int, info: dict, truncated: bool) -> None:
        info["terminal_observation"] = self._obs[i].copy()
        info["TimeLimit.truncated"] = truncated
        info["episode"] = {"r": float(self._ret[i]), "l": int(self._len[i]),
                           "t": round(time.perf_counter() - self._t0, 6)}
        self._alive[i] = False
        self._obs[i] = 0

    def close(self) -> None:
        for env in self.envs:
            env.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self.envs[i // self.n_agents], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        for i in self._get_indices(indices):
            setattr(self.envs[i // self.n_agents], attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> list[Any]:
        return [getattr(self.envs[i // self.n_agents], method_name)(*args, **kwargs)
                for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


class _ParallelMaker:
    """A picklable ``aerial_print_env.parallel_env(...)`` call in residual mode for a scenario."""

    def __init__(self, kwargs: dict[str, Any]) -> None:
        self.kwargs = kwargs

    def __call__(self) -> Any:
        import aerial_print_env.envs as envs

        return envs.parallel_env(**self.kwargs)


def shared_env_kwargs(cfg: Any) -> dict[str, Any]:
    """The ParallelEnv's kwargs for a training config: its scenario, residual mode, its env_kwargs."""
    from ..evaluation.scenarios import env_kwargs

    extra = {"overrides": {"env": {"control_mode": "residual"}}}
    extra = _merge(extra, dict(cfg.env_kwargs))
    return env_kwargs(cfg.scenario, extra=extra) if cfg.scenario else extra


def _merge(a: dict, b: dict) -> dict:
    from ..config.schema import merge

    return merge(a, b)


def make_shared_vec_env(cfg: Any, n_envs: int, seed: int,
                        factory: ParallelFactory | None = None) -> SharedPolicyVecEnv:
    """``n_envs`` copies of the ParallelEnv of ``cfg`` as one parameter-sharing VecEnv, seeded."""
    maker = factory or _ParallelMaker(shared_env_kwargs(cfg))
    venv = SharedPolicyVecEnv([maker for _ in range(n_envs)])
    venv.seed(seed)
    return venv
