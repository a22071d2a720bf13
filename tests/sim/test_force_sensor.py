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


def test_the_force_is_the_applied_load_over_the_vehicle_mass() -> None:
    # one controller tick per policy step: the step's mean is that tick's load, as MuJoCo holds it
    e = gym.make("AerialPrint-v0", scenario="disturbed",
                 overrides={"scenario": STEADY, "env": {"control_mode": "residual", "start": "segment",
                                                        "max_episode_s": 2.0, "observe_disturbance": True,
                                                        "policy_rate_hz": 100.0}})
    e.reset(seed=7)
    sim = e.unwrapped.sim
    for _ in range(10):
        e.step(np.zeros(6, np.float32))
    x = sim.data.xfrc_applied
    load = x[sim.index.body[0], :3] + x[sim._arm_body[0], :3]
    mass = float(sim.controller.params.mass[0])  # body, tank with the material left, arm
    np.testing.assert_allclose(sim.external_acceleration()[0], load / mass, rtol=1e-9, atol=1e-12)
    # a 3.6 m/s breeze against the vehicle's bluff drag: downwind, and not nothing
    acc = sim.external_acceleration()[0]
    assert acc[0] > 0 and acc[1] > 0 and np.linalg.norm(acc) > 0.01
    e.close()


def test_a_step_reads_the_mean_of_its_ticks() -> None:
    from aerial_print_env.sim.force_sensor import StepForce

    class Data:
        xfrc_applied = np.zeros((4, 6))

    f, d = StepForce(2), Data()
    f.start()
    for k in range(4):  # body 1 and arm 3 of UAV 0, body 2 and arm 0 of UAV 1
        d.xfrc_applied[:] = 0.0
        d.xfrc_applied[1, :3], d.xfrc_applied[3, 0], d.xfrc_applied[2, 2] = [k, 0, 0], 1.0, -2.0 * k
        f.add(d, np.array([1, 2]), np.array([3, 0]))
    np.testing.assert_allclose(f.sum / f.ticks[:, None], [[1.5 + 1.0, 0, 0], [0, 0, -3.0]])
    f.start()
    assert not f.sum.any() and not f.ticks.any()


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


def test_the_sensor_error_is_a_body_frame_bias_plus_white_noise_per_reading() -> None:
    from aerial_print_env.config.scenario import NoiseConfig
    from aerial_print_env.sim.force_sensor import ForceSensorError

    exact = np.array([[0.02, -0.01, 0.0], [0.0, 0.0, 0.0]])
    rot = np.stack([np.eye(3), np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])])  # yawed 90 deg
    ticks = np.array([4, 4])
    off = ForceSensorError(NoiseConfig(), 2, np.random.default_rng(0))
    assert not off.enabled and off.read(exact, rot, ticks, 0) is exact
    err = ForceSensorError(NoiseConfig(acceleration_std=0.02, acceleration_bias_std=0.01), 2, np.random.default_rng(0))
    first = err.read(exact, rot, ticks, 0)
    np.testing.assert_array_equal(err.read(exact, rot, ticks, 0), first)  # the same tick reads the same value
    body = np.stack([np.einsum("nji,nj->ni", rot, err.read(exact, rot, ticks, k) - exact) for k in range(1, 20001)])
    np.testing.assert_allclose(body.mean(0), err.bias, atol=0.01 * 5 / np.sqrt(20000))  # the bias, in the body frame
    np.testing.assert_allclose(body.std(0), 0.02 / 2, rtol=0.03)  # white per tick: a 4-tick mean has half its std
    assert 0.0 < np.abs(err.bias).max() < 0.05
    np.testing.assert_array_equal(err.read(exact, rot, np.array([0, 4]), -1)[0], exact[0])  # no reading yet


def test_a_reading_before_any_tick_draws_nothing() -> None:
    """Peeking at the sensor before the episode's first step reads 0 and moves no later reading."""
    from aerial_print_env.config.scenario import NoiseConfig
    from aerial_print_env.sim.force_sensor import ForceSensorError

    cfg = NoiseConfig(acceleration_std=0.02, acceleration_bias_std=0.01)
    exact, rot = np.array([[0.02, -0.01, 0.0]]), np.eye(3)[None]
    peeked, plain = (ForceSensorError(cfg, 1, np.random.default_rng(7)) for _ in range(2))
    np.testing.assert_array_equal(peeked.read(exact, rot, np.array([0]), 0), 0.0)
    np.testing.assert_array_equal(peeked.read(exact, rot, np.array([4]), 1), plain.read(exact, rot, np.array([4]), 1))


def test_noisy_reads_the_force_with_error_and_leaves_the_other_draws_alone() -> None:
    """In ``noisy`` the field carries the sensor's error; the flight (the other noise draws) is the one
    of the same seed without it, bit for bit."""
    kw = {"env": {"control_mode": "residual", "start": "segment", "max_episode_s": 1.0, "observe_disturbance": True}}
    zero = {"scenario": {"noise": {"acceleration_std": 0.0, "acceleration_bias_std": 0.0}}}
    envs = [gym.make("AerialPrint-v0", scenario="noisy", overrides=kw),
            gym.make("AerialPrint-v0", scenario="noisy", overrides={**kw, **zero})]
    for e in envs:
        e.reset(seed=3)
    for _ in range(5):
        for e in envs:
            e.step(np.zeros(6, np.float32))
    a, b = (e.unwrapped.sim for e in envs)
    np.testing.assert_array_equal(a.pos, b.pos)
    np.testing.assert_array_equal(a.measured.nozzle, b.measured.nozzle)
    exact = b.external_acceleration()  # the same flight, so the same exact force
    assert 0.003 < np.abs(a.external_acceleration() - exact).max() < 0.2
    assert not b.force_error.enabled and a.force_error.enabled
    for e in envs:
        e.close()


def test_the_disturbed_winds_force_per_kg_is_of_the_noisy_sensors_size() -> None:
    """The README's and noisy.yaml's scale: the disturbed wind pushes about 0.02 m/s^2, so the noisy
    force sensor's 0.02 m/s^2 white error and 0.01 m/s^2 bias are as large as what it measures."""
    e = gym.make("AerialPrint-v0", scenario="disturbed",
                 overrides={"env": {"control_mode": "residual", "start": "segment", "max_episode_s": 3.0,
                                    "policy_rate_hz": 10.0}})
    e.reset(seed=1000)
    reads = []
    for _ in range(20):
        e.step(np.zeros(6, np.float32))
        reads.append(e.unwrapped.sim.external_acceleration()[0].copy())
    e.close()
    assert 0.01 < np.linalg.norm(np.mean(reads, axis=0)) < 0.04


def test_a_step_reading_takes_only_its_own_steps_tick_noise() -> None:
    """With per-tick readings the step's reading takes the mean of that step's tick noise; a step
    without them (the mean of an earlier step never read) draws its own, so no stale noise leaks."""
    from aerial_print_env.config.scenario import NoiseConfig
    from aerial_print_env.sim.force_sensor import ForceSensorError

    err = ForceSensorError(NoiseConfig(acceleration_std=0.02, acceleration_bias_std=0.0), 1, np.random.default_rng(0))
    rot, exact, ticks = np.eye(3)[None], np.zeros((1, 3)), np.array([5])
    z = err.tick_noise(5, key=(1, 5))
    np.testing.assert_array_equal(err.read(exact, rot, ticks, (1, 5)), z.mean(axis=0))
    err.tick_noise(5, key=(1, 10))  # a step whose reading nobody asks for
    state = err.rng.bit_generator.state
    fresh = err.read(exact, rot, ticks, (1, 15))  # the next step drew no tick noise: its own draw
    assert err.rng.bit_generator.state != state
    assert abs(float(fresh[0, 0])) > 0
