"""The parameter-sharing VecEnv over a toy PettingZoo ParallelEnv."""

import numpy as np
import pytest
from gymnasium import spaces
from pettingzoo import ParallelEnv
from stable_baselines3 import PPO

from aerial_print_env.training.marl import SharedPolicyVecEnv


class ToyFleet(ParallelEnv):
    """Two agents; uav_0 lives 3 steps, uav_1 lives 5; observation = [step, agent index]."""

    metadata = {"name": "toy_fleet_v0"}
    render_mode = None

    def __init__(self):
        self.possible_agents = ["uav_0", "uav_1"]
        self.life = {"uav_0": 3, "uav_1": 5}

    def observation_space(self, agent):
        return spaces.Box(-100, 100, (2,), np.float32)

    def action_space(self, agent):
        return spaces.Box(-1, 1, (1,), np.float32)

    def reset(self, seed=None, options=None):
        self.agents = list(self.possible_agents)
        self.t = 0
        self.seed_seen = seed
        return {a: self._obs(a) for a in self.agents}, {a: {} for a in self.agents}

    def _obs(self, a):
        return np.array([self.t, self.possible_agents.index(a)], np.float32)

    def step(self, actions):
        assert set(actions) == set(self.agents)
        self.t += 1
        obs = {a: self._obs(a) for a in self.agents}
        rew = {a: 1.0 - abs(float(actions[a][0])) for a in self.agents}
        term = {a: self.t >= self.life[a] for a in self.agents}
        trunc = {a: False for a in self.agents}
        info = {a: {} for a in self.agents}
        self.agents = [a for a in self.agents if not term[a]]
        return obs, rew, term, trunc, info


def test_slots_follow_agents_and_black_death():
    venv = SharedPolicyVecEnv([ToyFleet, ToyFleet])
    assert venv.num_envs == 4
    venv.seed(7)
    obs = venv.reset()
    assert [e.seed_seen for e in venv.envs] == [7, 9]
    assert obs[:, 1].tolist() == [0, 1, 0, 1]
    zero = np.zeros((4, 1), np.float32)
    dones_per_step = []
    for _ in range(5):
        obs, rew, dones, infos = venv.step(zero)
        dones_per_step.append(dones.tolist())
        if dones[0] and not dones[1]:
            assert infos[0]["episode"]["l"] == 3 and infos[0]["terminal_observation"][0] == 3
    # uav_0 done at step 3, then zero obs/reward until the copy resets at step 5
    assert dones_per_step[2] == [True, False, True, False]
    assert dones_per_step[4] == [True, True, True, True]
    assert infos[1]["episode"]["l"] == 5
    assert obs[:, 0].tolist() == [0, 0, 0, 0]  # fresh episode


def test_black_death_slot_gets_zero_obs_and_reward():
    venv = SharedPolicyVecEnv([ToyFleet])
    venv.reset()
    for _ in range(3):
        venv.step(np.zeros((2, 1), np.float32))
    obs, rew, dones, _ = venv.step(np.zeros((2, 1), np.float32))
    assert np.all(obs[0] == 0) and rew[0] == 0 and not dones[0] and rew[1] == 1.0


def test_ppo_trains_on_the_shared_env():
    model = PPO("MlpPolicy", SharedPolicyVecEnv([ToyFleet]), n_steps=32, batch_size=32, n_epochs=1, seed=0)
    model.learn(64)
    assert model.num_timesteps >= 64


def test_mismatched_spaces_are_refused():
    class Odd(ToyFleet):
        def observation_space(self, agent):
            return spaces.Box(-1, 1, (3 if agent == "uav_1" else 2,), np.float32)

    with pytest.raises(ValueError, match="identical spaces"):
        SharedPolicyVecEnv([Odd])
