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


def _rollout(venv, steps: int) -> tuple[np.ndarray, list[np.ndarray], list[np.ndarray]]:
    obs0 = venv.reset()
    rng = np.random.default_rng(0)
    obs, rewards = [], []
    for _ in range(steps):
        o, r, _, _ = venv.step(rng.uniform(-0.5, 0.5, (venv.num_envs, 6)).astype(np.float32))
        obs.append(o)
        rewards.append(r)
    return obs0, obs, rewards


def test_batched_envs_in_processes_are_the_one_process_batched_env(kwargs) -> None:
    """2 processes x 2 lanes: 4 slots seeded seed + k (lane and process), reproducible, and slot by slot
    the trajectory of the 4-lane batched env in this process (each lane is the single env's, to 1e-9)."""
    venv = make_batched_vec_env(kwargs, 2, seed=7, procs=2)
    try:
        assert venv.num_envs == 4
        first = _rollout(venv, 60)  # 240 env steps, with autoresets (0.3 s episodes)
        assert venv.get_attr("np_random_seed") == [7, 8, 9, 10]  # set at the first reset: per lane and process
        assert venv.env_method("checked_action", np.zeros(6), indices=[1, 2])[0][0].shape == (6,)
        venv.seed(7)
        second = _rollout(venv, 60)
    finally:
        venv.close()
    one = make_batched_vec_env(kwargs, 4, seed=7)
    try:
        inproc = _rollout(one, 60)
    finally:
        one.close()
    for run in (second, inproc):
        np.testing.assert_array_equal(run[0], first[0])
        for a, b in zip(run[1] + run[2], first[1] + first[2]):
            np.testing.assert_array_equal(a, b)
    trajectories = {np.stack([o[k] for o in first[1]]).tobytes() for k in range(4)}
    assert len(trajectories) == 4  # four different episodes


def test_train_with_batched_envs_in_processes(tmp_path, kwargs) -> None:
    from stable_baselines3 import PPO

    from aerial_print_env.training.config import load_train_config
    from aerial_print_env.training.train import _GymMaker, train

    cfg = load_train_config(None, {"scenario": "", "batched": 2, "batched_procs": 2, "total_timesteps": 256,
                                   "eval_freq": 0, "checkpoint_freq": 0, "tensorboard": False,
                                   "ppo": {"n_steps": 32, "batch_size": 32, "n_epochs": 1}, "net_arch": [8]})
    result = train(cfg, tmp_path / "run", env_factory=_GymMaker("AerialPrint-v0", kwargs), progress=False)
    assert result.timesteps >= 256
    assert PPO.load(tmp_path / "run" / "policy.zip", device="cpu").n_envs == 4


def test_batched_procs_needs_batched() -> None:
    from aerial_print_env.config import ConfigError
    from aerial_print_env.training.config import load_train_config

    with pytest.raises(ConfigError, match="batched_procs"):
        load_train_config(None, {"batched_procs": 2})


def test_batched_workers_each_fly_one_scenario_of_the_mix(kwargs) -> None:
    """env.scenarios with batched workers: worker p flies the p mod k-th scenario, laid over the config
    as the single env lays the one it draws; a worker count that would unbalance the mix is refused."""
    from aerial_print_env.config import ConfigError
    from aerial_print_env.config.schema import merge, to_mapping
    from aerial_print_env.envs.single import AerialPrintEnv, scenario_configs
    from aerial_print_env.training.batched import worker_kwargs

    mix = merge(kwargs, {"overrides": {"env": {"scenarios": ["nominal", "noisy"]},
                                       "scenario": {"wind": {"random_heading": True}}}})
    venv = make_batched_vec_env(mix, 2, seed=3, procs=4)
    try:
        worlds = venv.get_attr("config")
    finally:
        venv.close()
    single = AerialPrintEnv(**mix)
    expected = scenario_configs(single.config)
    single.close()
    for slot, world in enumerate(worlds):
        name = ["nominal", "noisy"][(slot // 2) % 2]
        assert world.scenario.name == name and world.env.scenarios == ()
        want = to_mapping(expected[name])
        want["env"]["scenarios"] = []
        assert to_mapping(world) == want  # the single env's world for that scenario, setting for setting
    assert (worlds[2].scenario.noise.position_std, worlds[0].scenario.noise.position_std) == (0.002, 0.0)
    assert all(w.scenario.wind.random_heading for w in worlds)  # what the mix leaves alone stays
    with pytest.raises(ConfigError, match="batched_procs.*multiple of the 2 scenarios"):
        worker_kwargs(mix, 3)
    assert worker_kwargs(kwargs, 2) == [kwargs, kwargs]


def test_batched_training_with_periodic_evaluation_and_normalisation(tmp_path, kwargs) -> None:
    """SB3 syncs the normalisation statistics by walking both envs' wrapper chains level by level: the
    evaluation env mirrors the batched training env's (VecNormalize over VecMonitor)."""
    from aerial_print_env.training.config import load_train_config
    from aerial_print_env.training.train import _GymMaker, train

    cfg = load_train_config(None, {"scenario": "", "batched": 2, "total_timesteps": 128, "eval_freq": 32,
                                   "n_eval_episodes": 1, "checkpoint_freq": 0, "tensorboard": False,
                                   "normalize_obs": True, "normalize_reward": True,
                                   "ppo": {"n_steps": 32, "batch_size": 32, "n_epochs": 1}, "net_arch": [8]})
    result = train(cfg, tmp_path / "run", env_factory=_GymMaker("AerialPrint-v0", kwargs), progress=False)
    assert result.timesteps >= 128 and result.last_eval_mean_reward is not None


def test_worker_replies_come_back_in_the_order_of_the_indices(kwargs) -> None:
    venv = make_batched_vec_env(kwargs, 2, seed=7, procs=2)
    try:
        venv.reset()
        assert venv.get_attr("np_random_seed", indices=[2, 0, 3]) == [9, 7, 10]
        assert venv.get_attr("np_random_seed", indices=[1, 1]) == [8, 8]
    finally:
        venv.close()


def test_close_after_a_worker_failed_mid_step_returns(kwargs) -> None:
    """A worker's error leaves the other workers' replies unread; close reads them and stops every worker."""
    import threading

    venv = make_batched_vec_env(kwargs, 2, seed=7, procs=2)
    inner = venv.venv
    venv.reset()
    actions = np.zeros((4, 6), np.float32)
    actions[2] = np.nan  # worker 1 refuses a NaN action
    with pytest.raises(RuntimeError, match="worker failed"):
        venv.step(actions)
    closer = threading.Thread(target=venv.close, daemon=True)
    closer.start()
    closer.join(timeout=60)
    assert not closer.is_alive() and inner.closed
    assert not any(p.is_alive() for p in inner.processes)


def test_a_render_mode_builds_the_adapter(kwargs) -> None:
    """Only the batched env's render_env renders; SB3 sees one render mode for every slot."""
    venv = make_batched_vec_env({**kwargs, "render_mode": "rgb_array"}, 2, seed=0)
    try:
        assert venv.render_mode == "rgb_array"
    finally:
        venv.close()
