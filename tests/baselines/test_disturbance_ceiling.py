"""baselines/disturbance_ceiling.py: the oracle predicts the force the simulator applies, and feeding
it forward lowers the nozzle error against plain SE(3) in a steady wind."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from aerial_print_env.sim.references import NOZZLE

from .scripts import load_script

STEADY = {"wind": {"mean": [3.0, 2.0, 0.0], "gust_model": "none"}}  # a strong breeze, no gusts


@pytest.fixture(scope="module")
def script():
    return load_script("disturbance_ceiling")


@pytest.fixture(scope="module")
def env(script):
    e = gym.make("AerialPrint-v0", scenario="disturbed", overrides=script.overrides({"scenario": STEADY}))
    yield e
    e.close()


def _window(script, env, oracle: bool, seconds: float = 1.0) -> tuple[float, float]:
    """Mean true nozzle error (m) over a window, and the largest gap (N) between the oracle's force
    and the one the simulator then applied."""
    env.reset(seed=1000)
    sim = env.unwrapped.sim
    errors, gap = [], 0.0
    for _ in range(int(round(seconds / env.unwrapped.dt))):
        force = script.external_force(sim)
        action = np.zeros(6, np.float32)
        if oracle:
            action[:3] = np.clip(-force / script.vehicle_mass(sim) / script.RESIDUAL_ACC, -1.0, 1.0)
        _, _, terminated, truncated, _ = env.step(action)
        xfrc = sim.data.xfrc_applied
        gap = max(gap, float(np.abs(xfrc[sim.index.body[0], :3] + xfrc[sim._arm_body[0], :3] - force).max()))
        errors.append(np.linalg.norm(sim.nozzle[0] - sim.reference_rows()[0, NOZZLE]))
        assert not terminated and not truncated
    return float(np.mean(errors)), gap


def test_the_oracle_lowers_the_nozzle_error_in_a_steady_wind(script, env) -> None:
    plain, _ = _window(script, env, oracle=False)
    fed, gap = _window(script, env, oracle=True)
    assert gap < 1e-9  # the force fed forward is the one the tick applied
    assert fed < 0.75 * plain, (plain, fed)  # 10.2 -> 6.0 mm: the tilt held against the wind stays (docstring)


def test_the_mass_is_the_whole_vehicle_with_its_material(script, env) -> None:
    env.reset(seed=1000)
    sim = env.unwrapped.sim
    assert script.vehicle_mass(sim) == pytest.approx(float(sim.controller.params.mass[0]), rel=1e-9)


def test_the_summary_states_the_ratio_and_the_verdict(script) -> None:
    rows = [(label, [1.0], 0, 10) for label, *_ in script.rows_of()]
    rows[1] = (rows[1][0], [0.5], 0, 10)  # se3_dob as evaluated: the reference
    rows[4] = (rows[4][0], [0.45], 0, 10)  # oracle + DOB, the best: 10 % below, short of the target
    rows[-1] = (rows[-1][0], [0.3], 0, 10)
    text = "\n".join(script.summary(rows, 1))
    assert "| 0.90 |" in text and "not reached" in text and "within the bound" in text


def test_the_late_force_is_what_the_last_tick_applied(script, env) -> None:
    """The ideal accelerometer's rows feed forward the force the previous tick applied: the one the
    oracle predicted for it."""
    env.reset(seed=1000)
    sim = env.unwrapped.sim
    for _ in range(5):
        predicted = script.external_force(sim)
        env.step(np.zeros(6, np.float32))
        np.testing.assert_allclose(script.applied_force(sim), predicted, atol=1e-9)
    assert np.linalg.norm(predicted) > 0.05  # a strong breeze: the test sees a force
