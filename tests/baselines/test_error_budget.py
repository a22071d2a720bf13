"""baselines/error_budget.py: each budget scenario is nominal plus exactly one part of disturbed."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from aerial_print_env.config.scenario import ScenarioConfig
from aerial_print_env.config.schema import from_mapping, to_mapping

ROOT = Path(__file__).resolve().parents[2]


def _budget():
    spec = importlib.util.spec_from_file_location("error_budget", ROOT / "baselines" / "error_budget.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_each_budget_scenario_adds_one_disturbance() -> None:
    sc = {k: to_mapping(from_mapping(ScenarioConfig, v)) for k, v in _budget().budget_scenarios().items()}
    nominal, disturbed = sc["nominal"], sc["disturbed"]

    def changed(name: str) -> set[str]:
        return {k for k in nominal if k != "name" and sc[name][k] != nominal[k]}

    assert changed("wind") == {"wind"} and sc["wind"]["wind"] == disturbed["wind"]
    assert changed("arm") == {"arm_mode"} and sc["arm"]["arm_mode"] == "passive"
    assert changed("noise") == {"noise"} and sc["noise"]["noise"] == disturbed["noise"]
    assert changed("motor_lag") == {"motor_time_constant"}
    assert sc["noise_position"]["noise"]["attitude_std"] == 0.0 < sc["noise_position"]["noise"]["position_std"]
    assert sc["noise_attitude"]["noise"]["position_std"] == 0.0 < sc["noise_attitude"]["noise"]["attitude_std"]
    assert changed("all_but_noise") == {"wind", "arm_mode", "motor_time_constant"}
    assert {k: v for k, v in disturbed.items() if k != "name"} == \
        {k: v for k, v in to_mapping(from_mapping(ScenarioConfig, _budget().read_yaml(
            ROOT / "configs" / "disturbed.yaml")["scenario"])).items() if k != "name"}
