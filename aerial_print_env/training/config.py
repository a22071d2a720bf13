"""Every hyperparameter of a residual-policy training run, as a validated frozen dataclass.

A run is described by one YAML file (``baselines/configs/ppo.yaml``, ``sac.yaml``) loaded with
:func:`load_train_config`; unknown or out-of-range keys raise ``ConfigError`` naming the key.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..config.schema import ConfigError, bounded, choice, from_mapping, merge, nested, read_yaml


@dataclass(frozen=True)
class PPOConfig:
    """stable-baselines3 PPO settings (``n_steps`` is per environment)."""

    learning_rate: float = bounded(3e-4, lo=0.0, lo_open=True)
    lr_schedule: str = choice("constant", ("constant", "linear"))  # linear: down to 0 at total_timesteps
    n_steps: int = bounded(512, lo=2, hi=1_000_000)
    batch_size: int = bounded(128, lo=2, hi=1_000_000)
    n_epochs: int = bounded(10, lo=1, hi=1000)
    gamma: float = bounded(0.99, lo=0.0, hi=1.0)
    gae_lambda: float = bounded(0.95, lo=0.0, hi=1.0)
    clip_range: float = bounded(0.2, lo=0.0, lo_open=True, hi=1.0)
    ent_coef: float = bounded(0.0, lo=0.0)
    vf_coef: float = bounded(0.5, lo=0.0)
    max_grad_norm: float = bounded(0.5, lo=0.0, lo_open=True)
    log_std_init: float = bounded(-1.0, lo=-20.0, hi=2.0, doc="initial log std of the Gaussian residual")
    target_kl: float = bounded(0.0, lo=0.0, doc="early stop of an update past this KL (0: off)")
    zero_init_mean: bool = False  # start from the exact zero residual (the classical controller): no initial bias


@dataclass(frozen=True)
class SACConfig:
    """stable-baselines3 SAC settings."""

    learning_rate: float = bounded(3e-4, lo=0.0, lo_open=True)
    buffer_size: int = bounded(200_000, lo=100, hi=100_000_000)
    learning_starts: int = bounded(1000, lo=0)
    batch_size: int = bounded(256, lo=1, hi=1_000_000)
    tau: float = bounded(0.005, lo=0.0, lo_open=True, hi=1.0)
    gamma: float = bounded(0.99, lo=0.0, hi=1.0)
    train_freq: int = bounded(1, lo=1)
    gradient_steps: int = bounded(1, lo=-1)
    ent_coef: str = "auto_0.1"
    log_std_init: float = bounded(-3.0, lo=-20.0, hi=2.0, doc="gSDE only (use_sde); see zero_init_mean otherwise")
    zero_init_mean: bool = False  # start at the zero residual, with log std log_std_init on every input


@dataclass(frozen=True)
class TrainConfig:
    """A whole training run: algorithm, environment, parallelism, normalisation, callbacks, seed."""

    algo: str = choice("ppo", ("ppo", "sac"))
    seed: int = bounded(0, lo=0)
    total_timesteps: int = bounded(200_000, lo=1)
    time_limit_s: float = bounded(1800.0, lo=0.0, doc="stop training after this wall time, s (0: no limit)")
    env_id: str = "AerialPrint-v0"
    scenario: str = "disturbed"
    env_kwargs: dict = dataclasses.field(default_factory=dict)
    multi_agent: bool = False
    n_envs: int = bounded(2, lo=1, hi=256)
    vec_env: str = choice("subproc", ("subproc", "dummy"))
    batched: int = bounded(0, lo=0, hi=4096, doc="train on one batched vector env of this many sub-envs (one MuJoCo"
                           " world, envs.vector) instead of n_envs separate envs (0: off)")
    batched_procs: int = bounded(1, lo=1, hi=256, doc="with batched: this many batched envs, one per worker process"
                                 " (batched sub-envs each), joined into one VecEnv of batched * batched_procs envs")
    net_arch: tuple[int, ...] = bounded((64, 64), lo=1, hi=4096)
    activation: str = choice("tanh", ("tanh", "relu"))
    normalize_obs: bool = True
    normalize_reward: bool = True
    clip_obs: float = bounded(10.0, lo=0.0, lo_open=True)
    eval_freq: int = bounded(20_000, lo=0, doc="env steps between evaluations (0: none)")
    n_eval_episodes: int = bounded(4, lo=1, hi=10_000)
    eval_seed: int = bounded(10_000, lo=0, doc="first seed of the periodic evaluation episodes")
    checkpoint_freq: int = bounded(50_000, lo=0, doc="env steps between checkpoints (0: none)")
    target_freq: int = bounded(0, lo=0, doc="env steps between RMS-vs-SE(3) target checks (0: none)")
    target_seeds: tuple[int, ...] = bounded((20000, 20001, 20002, 20003), lo=0,
                                            doc="held-out seeds of the target check")
    target_goal: float = bounded(0.8, lo=0.0, lo_open=True,
                                 doc="RMS ratio policy / zero residual (the env's base law) that counts as reached")
    target_scenario: str = bounded("", doc="the scenario every target check flies, for an env that draws one per"
                                   " episode (env.scenarios); empty: the env's own")
    tensorboard: bool = True
    torch_threads: int = bounded(1, lo=1, hi=256)
    device: str = choice("cpu", ("cpu", "cuda", "auto"))
    verbose: int = bounded(0, lo=0, hi=2)
    ppo: PPOConfig = nested(PPOConfig)
    sac: SACConfig = nested(SACConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.env_kwargs, Mapping):
            raise ConfigError(f"config key 'env_kwargs' must be a mapping, got {self.env_kwargs!r}")
        if self.batched_procs > 1 and not self.batched:
            raise ConfigError(f"config key 'batched_procs' ({self.batched_procs}) needs 'batched' (sub-envs per"
                              " process) > 0")
        envs, named = ((self.batched * self.batched_procs, "batched * batched_procs") if self.batched
                       else (self.n_envs, "n_envs"))
        if self.algo == "ppo" and self.ppo.batch_size > self.ppo.n_steps * envs:
            raise ConfigError(
                f"config key 'ppo.batch_size' must be <= ppo.n_steps * {named}"
                f" = {self.ppo.n_steps * envs}, got {self.ppo.batch_size}"
            )
        if self.target_freq > 0 and self.checkpoint_freq > 0 and not self.multi_agent:
            # a checkpoint at every check's steps: both come every freq env steps, counted n_envs at a time
            for key in ("target_freq", "checkpoint_freq"):
                if getattr(self, key) % envs:
                    raise ConfigError(f"config key '{key}' ({getattr(self, key)}) must be a multiple of {named}"
                                      f" ({envs}), so that checkpoints and held-out checks fall on the same steps")


def load_train_config(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> TrainConfig:
    """Read a training YAML (defaults when ``path`` is None) with optional nested overrides."""
    data: dict[str, Any] = read_yaml(path) if path is not None else {}
    if overrides:
        data = merge(data, overrides)
    return from_mapping(TrainConfig, data)
