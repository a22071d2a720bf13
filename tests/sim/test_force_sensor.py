"""sim.force_sensor: the last tick's external force per kg is the load the simulator applied to body
and arm over the whole vehicle's mass, and the observation shows it in the body frame."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import aerial_print_env  # noqa: F401  (registers AerialPrint-v0)
from aerial_print_env.envs.observation import observation_structure

STEADY = {"wind": {"mean": [3.0, 2.0, 0.0], "gust_model": "none"}}  # a strong breeze, no gusts


@pytest.fixture(scope="module")
def env():
    e = gym.make("AerialPrint-v0", scenario="disturbed",
                 overrides={"scenario": STEADY, "env": {"control_mode": "residual", "start": "segment",
                                                        "max_episode_s": 2.0, "observe_disturbance": True}})
    yield e
    e.close()


def test_the_force_is_the_applied_load_over_the_vehicle_mass(env) -> None:
    env.reset(seed=7)
    sim = env.unwrapped.sim
    for _ in range(10):
        env.step(np.zeros(6, np.float32))
    x = sim.data.xfrc_applied
    load = x[sim.index.body[0], :3] + x[sim._arm_body[0], :3]
    mass = float(sim.controller.params.mass[0])  # body, tank with the material left, arm
    np.testing.assert_allclose(sim.external_acceleration()[0], load / mass, rtol=1e-9, atol=1e-12)
    # a 3.6 m/s breeze against the vehicle's bluff drag: downwind, and not nothing
    acc = sim.external_acceleration()[0]
    assert acc[0] > 0 and acc[1] > 0 and np.linalg.norm(acc) > 0.01


def test_the_observation_shows_it_in_the_body_frame_and_zero_at_reset(env) -> None:
    lay = observation_structure(env.unwrapped.config.env)["disturbance"]
    obs, _ = env.reset(seed=7)
    np.testing.assert_array_equal(obs[lay], 0.0)
    sim = env.unwrapped.sim
    for _ in range(3):
        obs, *_ = env.step(np.zeros(6, np.float32))
    body = sim.measured.rotation[0].T @ sim.external_acceleration()[0]
    np.testing.assert_allclose(obs[lay], body, rtol=1e-6, atol=1e-9)


def test_off_by_default() -> None:
    from aerial_print_env.config.env import EnvConfig

    assert "disturbance" not in observation_structure(EnvConfig())
