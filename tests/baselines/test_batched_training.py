"""The SB3 adapter of the batched vector env: VecEnv API, autoreset infos, a few PPO steps, the training option."""

from __future__ import annotations

import numpy as np
import pytest

from aerial_print_env.envs.small_world import small_world_kwargs
from aerial_print_env.training.batched import make_batched_vec_env


@pytest.fixture()
def kwargs(tmp_path_factory: pytest.TempPathFactory) -> dict:
    cache = str(tmp_path_factory.mktemp("cache"))
    return small_world_kwargs(env={"cache_dir": cache, "max_episode_s": 0.3, "start": "segment"})


def test_vec_env_steps_and_autoresets(kwargs) -> None:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    venv = make_batched_vec_env(kwargs, 3, seed=4)
    assert isinstance(venv, VecEnv) and venv.num_envs == 3
    obs = venv.reset()
    assert obs.shape == (3, *venv.observation_space.shape)
    ends = 0
    for _ in range(40):
        obs, reward, done, infos = venv.step(np.zeros((3, 6), np.float32))
        assert reward.dtype == np.float32 and len(infos) == 3
        for i in np.flatnonzero(done):
            ends += 1
            assert infos[i]["terminal_observation"].shape == obs[i].shape
            assert infos[i]["TimeLimit.truncated"] in (True, False)
            assert "episode" in infos[i] and "metrics" in infos[i]
    assert ends >= 3  # 0.3 s episodes at 50 Hz: each slot ended at least once
    venv.close()


def test_ppo_learns_on_the_batched_env(kwargs) -> None:
    import torch
    from stable_baselines3 import PPO

    venv = make_batched_vec_env(kwargs, 4, seed=0)
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=32, n_epochs=1, policy_kwargs={"net_arch": [8]}, seed=0,
                device="cpu")
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(64)
    assert model.num_timesteps >= 64
    assert any(not torch.equal(a, b) for a, b in zip(before, model.policy.parameters()))
    venv.close()


def test_train_with_the_batched_option(tmp_path, kwargs) -> None:
    from aerial_print_env.training.config import load_train_config
    from aerial_print_env.training.train import _GymMaker, train

    cfg = load_train_config(None, {"scenario": "", "batched": 4, "total_timesteps": 128,
                                   "eval_freq": 0, "checkpoint_freq": 0, "tensorboard": False,
                                   "ppo": {"n_steps": 32, "batch_size": 32, "n_epochs": 1}, "net_arch": [8]})
    result = train(cfg, tmp_path / "run", env_factory=_GymMaker("AerialPrint-v0", kwargs), progress=False)
    assert result.timesteps >= 128 and (tmp_path / "run" / "policy.zip").is_file()
