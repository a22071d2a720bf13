"""baselines/error_budget.py: each budget scenario is nominal plus exactly one part of noisy."""

from __future__ import annotations

from aerial_print_env.config.scenario import ScenarioConfig
from aerial_print_env.config.schema import from_mapping, to_mapping

from .scripts import ROOT, load_script


def _budget():
    return load_script("error_budget")


def _shipped(name: str) -> dict:
    return to_mapping(from_mapping(ScenarioConfig, _budget().read_yaml(ROOT / "configs" / f"{name}.yaml")["scenario"]))


def test_each_budget_scenario_adds_one_disturbance() -> None:
    sc = {k: to_mapping(from_mapping(ScenarioConfig, v)) for k, v in _budget().budget_scenarios().items()}
    nominal, noisy = sc["nominal"], sc["noisy"]

    def changed(name: str) -> set[str]:
        return {k for k in nominal if k != "name" and sc[name][k] != nominal[k]}

    assert changed("wind") == {"wind"} and sc["wind"]["wind"] == noisy["wind"]
    assert changed("arm") == {"arm_mode"} and sc["arm"]["arm_mode"] == "passive"
    assert changed("noise") == {"noise"} and sc["noise"]["noise"] == noisy["noise"]
    assert changed("motor_lag") == {"motor_time_constant"}
    assert sc["noise_position"]["noise"]["attitude_std"] == 0.0 < sc["noise_position"]["noise"]["position_std"]
    assert sc["noise_attitude"]["noise"]["position_std"] == 0.0 < sc["noise_attitude"]["noise"]["attitude_std"]
    assert changed("disturbed") == {"wind", "arm_mode", "motor_time_constant"}
    for name in ("disturbed", "noisy"):
        assert {k: v for k, v in sc[name].items() if k != "name"} == \
            {k: v for k, v in _shipped(name).items() if k != "name"}
