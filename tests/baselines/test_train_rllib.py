"""RLlib multi-agent training (baselines/train_rllib.py): the env wrapper, the command line, a smoke run.

The smoke run starts a local Ray with one remote env runner and trains PPO for two iterations on the
small world; it asserts that the shared policy's weights moved and that episode metrics were logged.
"""

import json

import numpy as np
import pytest
from gymnasium import spaces
from pettingzoo import ParallelEnv

try:
    import ray.rllib  # noqa: F401

    RAY = True
except ImportError:
    RAY = False

needs_ray = pytest.mark.skipif(not RAY, reason='ray[rllib] is not installed (pip install -e ".[rllib]")')


class MixedEnd(ParallelEnv):
    """uav_0 terminates after 2 steps; on step 4 uav_1 terminates and uav_2 is truncated together."""

    metadata = {"name": "mixed_end_v0"}
    render_mode = None

    def __init__(self):
        self.possible_agents = ["uav_0", "uav_1", "uav_2"]
        self.agents = []

    def observation_space(self, agent):
        return spaces.Box(-10, 10, (1,), np.float32)

    def action_space(self, agent):
        return spaces.Box(-1, 1, (1,), np.float32)

    def reset(self, seed=None, options=None):
        self.agents = list(self.possible_agents)
        self.t = 0
        return {a: np.zeros(1, np.float32) for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions):
        assert set(actions) == set(self.agents), (sorted(actions), self.agents)
        self.t += 1
        obs = {a: np.full(1, self.t, np.float32) for a in self.agents}
        term = {a: (a == "uav_0" and self.t == 2) or (a == "uav_1" and self.t == 4) for a in self.agents}
        trunc = {a: a == "uav_2" and self.t == 4 for a in self.agents}
        self.agents = [a for a in self.agents if not (term[a] or trunc[a])]
        return obs, {a: 1.0 for a in obs}, term, trunc, {a: {} for a in obs}


@needs_ray
def test_wrapper_ends_the_episode_when_the_last_agents_leave_mixed():
    from aerial_print_env.training.rllib_env import FleetMultiAgentEnv

    env = FleetMultiAgentEnv(env=MixedEnd())
    obs, _ = env.reset()
    alls = []
    while True:
        obs, rew, term, trunc, _ = env.step({a: np.zeros(1, np.float32) for a in env.agents})
        alls.append((term["__all__"], trunc["__all__"]))
        if term["__all__"] or trunc["__all__"]:
            break
        assert set(obs) >= set(env.agents)  # every live agent gets an observation, so RLlib gives it an action
    # RLlib's ParallelPettingZooEnv would say (False, False) on the mixed last step and never reset
    assert alls == [(False, False)] * 3 + [(False, True)]
    assert env.agents == []


@needs_ray
def test_wrapper_on_the_small_world_agents_leave_at_different_times(tmp_path):
    from aerial_print_env.training.rllib_env import FleetMultiAgentEnv

    env = FleetMultiAgentEnv({"small_world": True,
                              "overrides": {"env": {"policy_rate_hz": 10.0, "cache_dir": str(tmp_path)}}})
    assert env.possible_agents == ["uav_0", "uav_1"]
    env.reset(seed=0)
    left, steps = {}, 0
    while env.agents:
        acts = {a: np.zeros(6, np.float32) for a in env.agents}
        _, _, term, trunc, infos = env.step(acts)
        steps += 1
        for a in infos:
            if term[a] or trunc[a]:
                left[a] = steps
        assert term["__all__"] == (not env.agents)
    assert left["uav_0"] < left["uav_1"]  # uav_0 prints the bottom chunk and lands first
    assert not trunc["__all__"]


def test_cli_refuses_an_unknown_scenario(capsys):
    from aerial_print_env.training.rllib import main

    assert main(["--scenario", "no_such_world", "--iterations", "1"]) == 2
    assert "unknown scenario" in capsys.readouterr().err


@needs_ray
@pytest.mark.slow
def test_smoke_training_changes_the_shared_policy(tmp_path):
    from aerial_print_env.training.rllib import FINE_RESIDUAL, RLlibSettings, train_rllib

    env = {"policy_rate_hz": 10.0, "max_episode_s": 65.0, **FINE_RESIDUAL, "cache_dir": str(tmp_path / "cache")}
    s = RLlibSettings(iterations=2, num_env_runners=1, train_batch_size=700, minibatch_size=128, num_epochs=2,
                      hidden=(32, 32), seed=0, env_config={"small_world": True, "overrides": {"env": env}})
    result = train_rllib(s, tmp_path / "run")
    before, after = result.initial_weights, result.final_weights
    changed = [k for k in after if not np.array_equal(after[k], before[k])]
    assert changed, "no weight of the shared module changed"
    head = before["pi.net.mlp.0.bias"]  # mean (6) then log std (6) of the Gaussian residual
    assert np.allclose(head[6:], -1.0) and not np.any(before["pi.net.mlp.0.weight"][6:])  # log_std_init
    assert any(r["episode_return_mean"] is not None for r in result.iterations)
    assert all(r["iter_episodes"] >= 1 for r in result.iterations)  # episodes end within a 700-step sample
    assert all(r["iter_episode_return_mean"] is not None for r in result.iterations)
    assert all(r["iter_uav_finished_mean"] is not None for r in result.iterations)
    saved = json.loads(result.metrics_path.read_text())
    assert [r["iteration"] for r in saved["iterations"]] == [1, 2]
    assert saved["iterations"][-1]["env_steps_sampled_lifetime"] >= 1400
    assert saved["weights_change_l2"] > 0
    assert (result.checkpoint / "learner_group" / "learner" / "rl_module" / "shared").is_dir()


@needs_ray
def test_the_last_infos_hold_the_whole_episodes_summary():
    """RLlib hands its episode callback only the last piece of a long episode: the env's own summary,
    in the last step's infos, counts every step and every agent, those that left earlier too."""
    from aerial_print_env.training.rllib_env import EPISODE_KEY, FleetMultiAgentEnv

    env = FleetMultiAgentEnv(env=MixedEnd())
    env.reset()
    total = 0.0
    while True:
        _, rew, term, trunc, infos = env.step({a: np.zeros(1, np.float32) for a in env.agents})
        total += sum(rew.values())
        if term["__all__"] or trunc["__all__"]:
            break
        assert all(EPISODE_KEY not in i for i in infos.values())
    assert total == 10.0  # 3 agents for 2 steps, 2 for 2 more
    assert all(i[EPISODE_KEY] == {"return": 10.0, "failed": 0, "finished": 0} for i in infos.values())
    assert set(infos) == {"uav_1", "uav_2"}  # uav_0 left before: only the summary counts it


@needs_ray
def test_every_episode_of_every_env_gets_its_own_seed():
    """Seeded from the run's seed, the env runner and the env's place in it, and the episode's number:
    RLlib's own seeds (seed + runner + env) collide across runners, and its later resets are unseeded."""
    from ray.rllib.env.env_context import EnvContext

    from aerial_print_env.training.rllib_env import FleetMultiAgentEnv

    seen = []

    class Recording(MixedEnd):
        def reset(self, seed=None, options=None):
            seen.append(seed)
            return super().reset(seed, options)

    def seeds(worker, vector, episodes=2):
        env = FleetMultiAgentEnv(EnvContext({"seed": 0}, worker_index=worker, vector_index=vector), env=Recording())
        seen.clear()  # the wrapper's own reset as it is built
        for k in range(episodes):
            env.reset(seed=worker + vector if k == 0 else None)  # as RLlib seeds them
        return list(seen)

    a, b = seeds(1, 1), seeds(2, 0)  # RLlib would give both seed 2
    assert None not in a and len(set(a + b)) == 4
    assert seeds(1, 1) == a  # reproducible


def test_a_scenario_name_travels_as_its_name(tmp_path):
    from aerial_print_env.training.rllib import build_parser, settings_from_args

    s = settings_from_args(build_parser().parse_args(["--scenario", "disturbed"]))
    assert s.env_config["scenario"] == "disturbed"  # another machine finds it in its own package
    yaml_file = tmp_path / "mine.yaml"
    yaml_file.write_text("scenario: {name: mine}\n")
    s = settings_from_args(build_parser().parse_args(["--scenario", str(yaml_file)]))
    assert s.env_config["scenario"] == str(yaml_file.resolve())


@needs_ray
def test_rllibs_env_check_passes_when_an_agent_leaves_at_the_first_step():
    """The dome's 8-UAV fleet has a UAV with no chunk, finished at the first step; RLlib's check (one
    step of random actions, run in every env runner) wants each observed agent among ``env.agents``."""
    from ray.rllib.utils.pre_checks.env import check_multiagent_environments

    from aerial_print_env.training.rllib_env import FleetMultiAgentEnv

    class EarlyLeaver(MixedEnd):
        def step(self, actions):
            assert set(actions) == set(self.agents), (sorted(actions), self.agents)
            self.t += 1
            obs = {a: np.full(1, self.t, np.float32) for a in self.agents}
            term = {a: a == "uav_0" or self.t >= 3 for a in self.agents}
            self.agents = [a for a in self.agents if not term[a]]
            return obs, {a: 1.0 for a in obs}, term, {a: False for a in obs}, {a: {} for a in obs}

    env = FleetMultiAgentEnv(env=EarlyLeaver())
    check_multiagent_environments(env)
    env.reset()
    env.step({a: np.zeros(1, np.float32) for a in env.agents})
    assert env.agents == ["uav_0", "uav_1", "uav_2"]  # uav_0 left in this step: still listed, for this step
    env.step({a: np.zeros(1, np.float32) for a in env.agents})  # its action is dropped, not refused
    assert env.agents == ["uav_1", "uav_2"]
