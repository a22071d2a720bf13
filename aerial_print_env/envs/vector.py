"""``AerialPrint-v0`` batched: N independent single-UAV episodes flown as N UAVs of one MuJoCo world.

``gym.make_vec("AerialPrint-v0", num_envs=N, vectorization_mode="vector_entry_point")`` (or
:class:`AerialPrintVectorEnv` directly) takes the single env's keywords. Each of the N sub-envs is
an :class:`~aerial_print_env.envs.single.AerialPrintEnv` for its bookkeeping (chunk and start drawn
per episode from its own seed, deposition, material, failures, reference, observation, reward,
info), while their simulators' physics runs in one :class:`~aerial_print_env.sim.batch.BatchWorld`:
one compiled control tick and one ``mj_step`` per controller tick for all of them. The sub-envs
do not see each other (contacts are off and no rotor wake crosses sub-envs, so their UAVs may share
one place, ``env_spacing`` 0 m, the default; each is read in its own frame; wind gusts and sensor
noise come from each sub-env's own generator), so sub-env i's trajectory is the
single env's for the same seed (``tests/envs/test_vector.py``: bit for bit; to 1e-9 with a spacing).

Autoreset: ``AutoresetMode.SAME_STEP`` (``metadata["autoreset_mode"]``), as Stable-Baselines3
expects: a sub-env whose episode ends is reset within the same ``step``; the returned observation
is the new episode's first, and ``info["final_obs"]`` / ``info["final_info"]`` (masks
``info["_final_obs"]``, ``info["_final_info"]``) hold the ended episode's last observation and
info. Seeds: ``reset(seed=s)`` seeds sub-env i with ``s + i``; a list gives one seed per sub-env.
``render()`` renders sub-env ``render_env`` (default 0) with ``render_mode``.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..config import ConfigError
from ..sim.batch import BatchWorld
from ..sim.tick import RES_ACC, RES_POS, RES_WIDTH
from .common import ACTION_ACC, ACTION_DIM, ACTION_POS
from .single import AerialPrintEnv


class AerialPrintVectorEnv(VectorEnv):
    """N single-UAV episodes in one MuJoCo world, stepped together (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 25, "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int = 1, *, render_env: int = 0, env_spacing: float = 0.0,
                 **kwargs: Any) -> None:
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if not 0 <= render_env < num_envs:
            raise ValueError(f"render_env must index one of the {num_envs} sub-envs, got {render_env!r}")
        kwargs = dict(kwargs)
        self.render_mode = kwargs.pop("render_mode", None)
        self.render_env = int(render_env)
        first = AerialPrintEnv(**kwargs, render_mode=self.render_mode if render_env == 0 else None)
        if first.config.env.structures:
            first.close()
            self.envs = []  # nothing left for close() when the refused env is collected
            raise ConfigError("the batched vector env flies one plan's tracks in one world; env.structures"
                              f" ({list(first.config.env.structures)}) is supported by the single env only")
        kwargs["assets"] = first.assets
        self.envs = [first] + [AerialPrintEnv(**kwargs, render_mode=self.render_mode if i == render_env else None)
                               for i in range(1, int(num_envs))]
        self.num_envs = int(num_envs)
        self.config = first.config
        self.env_spacing = float(env_spacing)
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.world: BatchWorld | None = None
        self._residual = np.zeros((self.num_envs, RES_WIDTH))

    def _load(self, i: int) -> None:
        sim = self.envs[i].sim
        if self.world is None:
            self.world = BatchWorld(sim, self.num_envs, self.envs[0].assets.tracks, self.env_spacing)
        self.world.load(i, sim)

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict | None = None) -> tuple[np.ndarray, dict]:
        """Reset every sub-env (seeds ``seed + i``, or one per sub-env from a list)."""
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"reset needs one seed per sub-env ({self.num_envs}), got {len(seeds)}")
        obs, infos = [], {}
        for i, (env, s) in enumerate(zip(self.envs, seeds)):
            o, info = env.reset(seed=s, options=options)
            self._load(i)
            obs.append(o)
            infos = self._add_info(infos, info, i)
        return np.stack(obs), infos

    def _actions(self, actions: Any) -> np.ndarray | None:
        """The validated actions (N, 6) float64 as each sub-env checks its own (None: classical mode)."""
        env = self.config.env
        if env.control_mode != "residual":
            return None
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, ACTION_DIM):
            raise ValueError(f"actions must have shape ({self.num_envs}, {ACTION_DIM}), got {a.shape}")
        if not (np.all(np.isfinite(a)) and np.all(np.abs(a) <= 1.0)):  # the sub-env's own check names the problem
            a = np.stack([self.envs[i].checked_action(a[i])[0] for i in range(self.num_envs)])
        return a

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """One policy step of every sub-env; ended episodes reset in the same step (SAME_STEP)."""
        if self.world is None:
            raise RuntimeError("step() called before reset()")
        a = self._actions(actions)
        residual = None
        if a is not None:
            env = self.config.env
            residual = self._residual
            residual[:, RES_ACC] = a[:, ACTION_ACC] * env.residual_acceleration
            residual[:, RES_POS] = a[:, ACTION_POS] * env.residual_position
        reports = self.world.step(residual)
        n = self.num_envs
        obs = np.empty((n, *self.single_observation_space.shape), np.float32)
        rewards = np.empty(n)
        terminated, truncated = np.zeros(n, bool), np.zeros(n, bool)
        infos: dict = {}
        for i, (env, report) in enumerate(zip(self.envs, reports)):
            o, r, te, tr, info = env.after_sim_step(None if a is None else a[i:i + 1], report)
            rewards[i], terminated[i], truncated[i] = r, te, tr
            if te or tr:
                infos = self._add_info(infos, {"final_obs": o, "final_info": info}, i)
                o, info = env.reset()
                self._load(i)
            obs[i] = o
            infos = self._add_info(infos, info, i)
        return obs, rewards, terminated, truncated, infos

    def render(self) -> np.ndarray | None:
        """Sub-env ``render_env``'s frame (its ``render_mode``)."""
        return self.envs[self.render_env].render()

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call method (or read attribute) ``name`` of every sub-env."""
        out = []
        for env in self.envs:
            attr = getattr(env, name)
            out.append(attr(*args, **kwargs) if callable(attr) else attr)
        return tuple(out)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        return tuple(getattr(env, name) for env in self.envs)

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()
