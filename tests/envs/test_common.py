"""resolve_config (a named scenario is the base that overrides adjust) and the observation memory."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from aerial_print_env.config import ConfigError
from aerial_print_env.config.env import EnvConfig
from aerial_print_env.envs.common import resolve_config
from aerial_print_env.envs.observation import ObservationMemory
from aerial_print_env.sim.references import NOZZLE


def test_overrides_apply_over_a_named_scenario() -> None:
    cfg, _ = resolve_config({"scenario": "disturbed",
                             "overrides": {"scenario": {"wind": {"random_heading": True}}, "env": {"chunk": 2}}})
    assert cfg.scenario.name == "disturbed" and cfg.scenario.arm_mode == "passive"
    assert cfg.scenario.wind.random_heading and cfg.scenario.wind.mean == (1.2, 0.8, 0.0)
    assert cfg.env.chunk == 2


def test_unknown_keyword_and_scenario_are_named() -> None:
    with pytest.raises(ConfigError, match="'colour'"):
        resolve_config({"colour": 1})
    with pytest.raises(ConfigError, match="stormy"):
        resolve_config({"scenario": "stormy"})


def _stub_sim(nozzle: np.ndarray, planned: np.ndarray) -> SimpleNamespace:
    rows = np.zeros((len(planned), 40))
    rows[:, NOZZLE] = planned
    return SimpleNamespace(measured=SimpleNamespace(nozzle=nozzle), reference_rows=lambda: rows)


@pytest.mark.parametrize("reference", ["plan", "commanded"])
def test_filtered_error_from_the_plan_or_from_where_the_residual_sent_the_nozzle(reference: str) -> None:
    cfg = EnvConfig(error_filter_s=0.5, error_filter_reference=reference, residual_position=0.01,
                    residual_acceleration=0.2)
    kx = 16.0
    mem = ObservationMemory(2, cfg, dt=0.1, kx=kx)
    action = np.array([[0.0, 0.0, 0.0, 0.5, 0.0, 0.0], [0.0, 0.4, 0.0, 0.0, 0.0, -1.0]])
    shift = np.array([[0.005, 0.0, 0.0], [0.0, 0.4 * 0.2 / kx, -0.01]])  # where the residual moved the nozzle
    bias = np.array([[0.002, -0.001, 0.0], [0.0, 0.003, 0.001]])
    sim = _stub_sim(bias + shift, np.zeros((2, 3)))  # the nozzle went where it was sent, plus the bias
    for _ in range(200):
        mem.update(sim, action)
    expected = bias if reference == "commanded" else bias + shift
    np.testing.assert_allclose(mem.error, expected, atol=1e-12)
    mem.update(sim, None)  # no residual (classical): nothing to subtract
    np.testing.assert_allclose(mem.error, expected + mem.alpha * (bias + shift - expected), atol=1e-12)


def test_observation_structure_names_every_value_once() -> None:
    from aerial_print_env.config.env import EnvConfig
    from aerial_print_env.envs.observation import obs_dim, observation_structure

    for cfg in (EnvConfig(), EnvConfig(lookahead_points=2, error_filter_s=1.0, observe_previous_action=True)):
        layout = observation_structure(cfg)
        covered = np.concatenate([np.arange(obs_dim(cfg))[sl] for sl in layout.values()])
        assert sorted(covered.tolist()) == list(range(obs_dim(cfg)))
    assert layout["filtered_error"] == slice(34, 37) and layout["previous_action"] == slice(37, 43)
