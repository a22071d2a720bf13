"""``env.scenarios``: the single env draws each episode's world from named scenarios, laid over the
config, reproducibly; each flies its own simulator; bad mixes are refused."""

from __future__ import annotations

import numpy as np
import pytest

from aerial_print_env.config import ConfigError, load_config
from aerial_print_env.envs.single import AerialPrintEnv, scenario_configs
from aerial_print_env.envs.vector import AerialPrintVectorEnv

MIX = ("nominal", "noisy", "disturbed")


def test_each_scenario_is_laid_over_the_config() -> None:
    cfg = load_config(None, {"env": {"scenarios": list(MIX)},
                             "scenario": {"wind": {"random_heading": True, "mean_scale": [0.0, 2.0]}}})
    worlds = scenario_configs(cfg)
    assert list(worlds) == list(MIX)
    assert worlds["nominal"].scenario.noise.position_std == 0.0
    assert worlds["noisy"].scenario.noise.position_std == 0.002
    assert worlds["disturbed"].scenario.arm_mode == "passive" and worlds["nominal"].scenario.arm_mode == "fleet"
    assert worlds["disturbed"].scenario.wind.mean == (1.2, 0.8, 0.0)
    # what the scenario does not name stays: the training's randomised wind applies to every draw
    assert all(w.scenario.wind.random_heading and w.scenario.wind.mean_scale == (0.0, 2.0) for w in worlds.values())


def test_resets_draw_every_scenario_reproducibly(kwargs) -> None:
    env = AerialPrintEnv(**kwargs(scenarios=list(MIX), start="segment", max_episode_s=0.5))
    drawn = [env.reset(seed=s)[1]["scenario"] for s in range(12)]
    assert set(drawn) == set(MIX)
    again = AerialPrintEnv(**kwargs(scenarios=list(MIX), start="segment", max_episode_s=0.5))
    assert [again.reset(seed=s)[1]["scenario"] for s in range(12)] == drawn
    # each world flies its own simulator: noise only where the scenario has it
    _, info = env.reset(seed=0, options={"scenario": "noisy"})
    assert info["scenario"] == "noisy" and env.sim.config.scenario.noise.position_std > 0
    noisy_sim = env.sim
    env.step(np.zeros(6, np.float32))
    assert np.abs(env.sim.measured.position - env.sim.pos).max() > 0
    env.reset(seed=0, options={"scenario": "nominal"})
    assert env.sim is not noisy_sim
    _, _, _, _, info = env.step(np.zeros(6, np.float32))
    np.testing.assert_array_equal(env.sim.measured.position, env.sim.pos)
    assert info["scenario"] == "nominal"
    with pytest.raises(ValueError, match="'windy' is not one of env.scenarios"):
        env.reset(seed=0, options={"scenario": "windy"})


def test_an_episode_in_a_drawn_scenario_is_that_scenarios_episode(kwargs) -> None:
    """On a ``disturbed`` config, a drawn ``nominal`` world (calm, rigid arm, no lag: nothing random)
    flies exactly as the env made for ``nominal`` alone, from the same start."""
    mixed = AerialPrintEnv(scenario="disturbed", **kwargs(scenarios=["nominal", "disturbed"], start="segment",
                                                          max_episode_s=1.0))
    alone = AerialPrintEnv(scenario="nominal", **kwargs(start="segment", max_episode_s=1.0))
    _, info = mixed.reset(seed=3, options={"scenario": "nominal", "chunk": 0, "row": 40})
    alone.reset(seed=3, options={"chunk": 0, "row": 40})
    assert info["scenario"] == "nominal" and mixed.config.scenario.name == "disturbed"
    got, want = mixed.sim.config.scenario, alone.sim.config.scenario
    assert (got.wind.mean, got.wind.gust_model, got.noise, got.arm_mode, got.motor_time_constant) == \
        (want.wind.mean, want.wind.gust_model, want.noise, want.arm_mode, want.motor_time_constant)
    for _ in range(10):
        a = np.full(6, 0.1, np.float32)
        mixed.step(a)
        alone.step(a)
    np.testing.assert_array_equal(mixed.sim.nozzle, alone.sim.nozzle)


def test_bad_mixes_are_refused(kwargs) -> None:
    with pytest.raises(ConfigError, match=r"env.scenarios\[1\]' = 'noisy' is listed twice"):
        load_config(None, {"env": {"scenarios": ["noisy", "noisy"]}})
    with pytest.raises(ConfigError, match="unknown scenario 'stormy'"):
        AerialPrintEnv(**kwargs(scenarios=["nominal", "stormy"]))
    with pytest.raises(ConfigError, match="supported by the single env only"):
        AerialPrintVectorEnv(2, **kwargs(scenarios=list(MIX)))
