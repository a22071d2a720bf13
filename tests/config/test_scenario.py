"""ScenarioConfig and EnvConfig: defaults, the shipped YAML scenarios, and refusal of bad keys."""

from __future__ import annotations

import dataclasses

import pytest

from aerial_print_env.config import CONFIG_DIR, ConfigError, load_config
from aerial_print_env.config.scenario import ScenarioConfig
from aerial_print_env.evaluation.scenarios import ALL_SCENARIOS, scenario_path


def test_defaults_are_calm() -> None:
    cfg = load_config()
    assert cfg.scenario.wind.gust_model == "none"
    assert cfg.scenario.wind.mean == (0.0, 0.0, 0.0)
    assert cfg.env.control_mode == "classical"


@pytest.mark.parametrize("name", ALL_SCENARIOS)
def test_shipped_scenarios_load(name: str) -> None:
    cfg = load_config(CONFIG_DIR / f"{name}.yaml")
    assert cfg.scenario.name == name


def test_disturbed_scenario_disturbs() -> None:
    sc = load_config(CONFIG_DIR / "disturbed.yaml").scenario
    assert sc.wind.gust_model == "dryden" and max(sc.wind.gust_std) > 0
    assert sc.effective_arm_mode("rigid") == "passive"
    assert sc.effective_motor_time_constant(0.0) == pytest.approx(0.03)
    assert sc.noise.position_std == 0.0  # sensing is exact; configs/noisy.yaml adds the noise


def test_windy_scenario_is_nominal_in_a_gusty_5_m_s_breeze_with_the_shared_air() -> None:
    nominal = load_config(CONFIG_DIR / "nominal.yaml").scenario
    windy = load_config(scenario_path("windy")).scenario
    assert sum(x * x for x in windy.wind.mean) ** 0.5 == pytest.approx(5.0)
    assert windy.wind.gust_model == "dryden" and min(windy.wind.gust_std) > 0
    assert windy.aero.downwash and windy.aero.rotor_drag and windy.aero.arm_load
    assert not nominal.aero.rotor_drag and not nominal.aero.arm_load and nominal.aero.downwash
    assert dataclasses.replace(windy, name="nominal", wind=nominal.wind, aero=nominal.aero) == nominal


def test_noisy_scenario_is_disturbed_plus_noise() -> None:
    disturbed = load_config(CONFIG_DIR / "disturbed.yaml").scenario
    noisy = load_config(CONFIG_DIR / "noisy.yaml").scenario
    assert noisy.noise.position_std > 0 and noisy.noise.attitude_std > 0
    assert dataclasses.replace(noisy, name="disturbed", noise=disturbed.noise) == disturbed


def test_fleet_arm_mode_kept_by_default() -> None:
    assert ScenarioConfig().effective_arm_mode("actuated") == "actuated"
    assert ScenarioConfig().effective_motor_time_constant(0.02) == 0.02


@pytest.mark.parametrize(
    "override, key",
    [
        ({"scenario": {"wind": {"gust_model": "turbulent"}}}, "scenario.wind.gust_model"),
        ({"scenario": {"noise": {"position_std": -1.0}}}, "scenario.noise.position_std"),
        ({"scenario": {"windy": 1}}, "scenario.windy"),
        ({"scenario": {"wind": {"mean_scale": [1.5, 0.5]}}}, "scenario.wind.mean_scale"),
        ({"scenario": {"wind": {"mean_scale": [-1.0, 1.0]}}}, "scenario.wind.mean_scale"),
        ({"scenario": {"arm_mode": "floppy"}}, "scenario.arm_mode"),
        ({"env": {"control_mode": "learned"}}, "env.control_mode"),
        ({"env": {"policy_rate_hz": 0.0}}, "env.policy_rate_hz"),
    ],
)
def test_bad_keys_name_the_key(override: dict, key: str) -> None:
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        load_config(overrides=override)


def test_gusts_need_a_strength() -> None:
    with pytest.raises(ConfigError, match="gust_std"):
        load_config(overrides={"scenario": {"wind": {"gust_model": "ou"}}})
