"""Wind gusts and sensor noise: statistics, seeding and exactness when switched off."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aerial_print_env.config.scenario import NoiseConfig, WindConfig
from aerial_print_env.sim.disturbances import (M_ARM, M_ARM_RATE, Z_ARM_RATE, SensorNoise, Wind, episode_mean,
                                                small_rotations)


def test_calm_wind_gives_pure_drag() -> None:
    wind = Wind(WindConfig(), 3, np.random.default_rng(0))
    v = np.array([[1.0, 0, 0], [0, 0, 0], [0, -2.0, 0]])
    f = wind.force(v)
    k = 0.5 * 1.225 * 0.08
    np.testing.assert_allclose(f, -k * np.linalg.norm(v, axis=1, keepdims=True) * v)


def test_steady_wind_pushes_downwind() -> None:
    wind = Wind(WindConfig(mean=(2.0, 0.0, 0.0)), 2, np.random.default_rng(0))
    f = wind.force(np.zeros((2, 3)))
    assert np.all(f[:, 0] > 0) and np.allclose(f[:, 1:], 0)
    assert f[0, 0] == pytest.approx(0.5 * 1.225 * 0.08 * 4.0)


def test_gust_statistics_match_config() -> None:
    cfg = WindConfig(gust_model="ou", gust_std=(1.0, 0.5, 0.0), gust_time_constant=0.5, gust_shared=0.0)
    wind = Wind(cfg, 50, np.random.default_rng(1))
    samples = []
    for _ in range(2000):
        wind.step(0.05)
        samples.append(wind.velocity())
    s = np.asarray(samples)
    std = s.reshape(-1, 3).std(axis=0)
    np.testing.assert_allclose(std, [1.0, 0.5, 0.0], atol=0.06)
    # lag-one autocorrelation of an OU process sampled at dt is exp(-dt / tau)
    x = s[:, :, 0]
    r = np.mean(x[1:] * x[:-1]) / np.mean(x * x)
    assert r == pytest.approx(math.exp(-0.05 / 0.5), abs=0.02)


def test_shared_gusts_are_common_to_the_fleet() -> None:
    cfg = WindConfig(gust_model="ou", gust_std=(1.0, 1.0, 1.0), gust_shared=1.0)
    wind = Wind(cfg, 4, np.random.default_rng(2))
    wind.step(0.1)
    v = wind.velocity()
    np.testing.assert_allclose(v, np.broadcast_to(v[0], v.shape))


def test_dryden_time_constant_from_length_scale() -> None:
    cfg = WindConfig(mean=(4.0, 3.0, 0.0), gust_model="dryden", gust_std=(1, 1, 1), gust_length_scale=25.0)
    assert Wind(cfg, 1, np.random.default_rng(0)).time_constant == pytest.approx(5.0)


def test_gusts_are_seeded() -> None:
    cfg = WindConfig(gust_model="ou", gust_std=(1.0, 1.0, 1.0))
    runs = []
    for _ in range(2):
        w = Wind(cfg, 3, np.random.default_rng(7))
        for _ in range(10):
            w.step(0.02)
        runs.append(w.velocity())
    np.testing.assert_array_equal(runs[0], runs[1])


def test_fixed_mean_wind_draws_nothing() -> None:
    rng = np.random.default_rng(5)
    before = rng.bit_generator.state
    np.testing.assert_array_equal(episode_mean(WindConfig(mean=(1.2, 0.8, 0.1)), rng), [1.2, 0.8, 0.1])
    assert rng.bit_generator.state == before  # fixed-wind episodes keep their gusts
    np.testing.assert_allclose(episode_mean(WindConfig(mean=(1.0, 0.0, 0.0), mean_scale=(0.5, 0.5)), rng), [0.5, 0, 0])


def test_random_heading_and_scale_keep_the_wind_plausible() -> None:
    cfg = WindConfig(mean=(1.2, 0.8, 0.3), random_heading=True, mean_scale=(0.0, 1.5))
    means = np.array([episode_mean(cfg, np.random.default_rng(seed)) for seed in range(400)])
    scale = means[:, 2] / 0.3
    assert 0.0 <= scale.min() and scale.max() <= 1.5 and scale.std() > 0.3
    np.testing.assert_allclose(np.linalg.norm(means[:, :2], axis=1), scale * math.hypot(1.2, 0.8), rtol=1e-12)
    headings = np.arctan2(means[:, 1], means[:, 0])
    assert np.histogram(headings, bins=4, range=(-math.pi, math.pi))[0].min() > 60  # all around
    again = episode_mean(cfg, np.random.default_rng(7))
    np.testing.assert_array_equal(again, means[7])


def test_noise_off_is_exact_and_on_has_the_right_spread() -> None:
    rng = np.random.default_rng(3)
    n = 20000
    pos, vel, om = np.zeros((n, 3)), np.ones((n, 3)), np.zeros((n, 3))
    rot, arm = np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), np.zeros(n)
    off = SensorNoise(NoiseConfig(), n, rng).apply(pos, vel, rot, om, arm)
    assert all(a is b for a, b in zip(off, (pos, vel, rot, om, arm)))
    cfg = NoiseConfig(position_std=0.01, velocity_std=0.1, attitude_std=0.02, arm_angle_std=0.05)
    p, v, r, w, a = SensorNoise(cfg, n, rng).apply(pos, vel, rot, om, arm)
    assert p.std() == pytest.approx(0.01, rel=0.05)
    assert (v - 1).std() == pytest.approx(0.1, rel=0.05)
    assert a.std() == pytest.approx(0.05, rel=0.05)
    np.testing.assert_allclose(w, 0.0)
    np.testing.assert_allclose(r @ np.transpose(r, (0, 2, 1)), np.broadcast_to(np.eye(3), r.shape), atol=1e-12)
    angle = np.arccos(np.clip((np.trace(r, axis1=1, axis2=2) - 1) / 2, -1, 1))
    # the angle of a 3-D Gaussian rotation vector is Maxwell distributed: RMS = sqrt(3) sigma
    assert np.sqrt(np.mean(angle**2)) == pytest.approx(math.sqrt(3) * 0.02, rel=0.05)


def test_small_rotations_are_rotations() -> None:
    rv = np.random.default_rng(0).normal(size=(10, 3))
    r = small_rotations(rv)
    np.testing.assert_allclose(np.linalg.det(r), 1.0)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", r, rv), rv, atol=1e-12)  # the axis is fixed


def test_compiled_measurement_matches_the_numpy_noise_and_arm() -> None:
    """SensorNoise.measure (one compiled call) gives what apply() and the arm's forward map give
    for the same draws; draws come in blocks but follow from the seed alone."""
    n, l_ex, l_g = 5, 0.05, 0.4
    cfg = NoiseConfig(position_std=0.01, velocity_std=0.1, attitude_std=0.05, angular_velocity_std=0.02,
                      arm_angle_std=0.05, arm_rate_std=0.2)
    rng = np.random.default_rng(11)
    pos, vel, om = rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    rot, arm, arm_rate = small_rotations(rng.normal(size=(n, 3))), rng.normal(0.3, 0.1, n), rng.normal(size=n)
    a, b = SensorNoise(cfg, n, np.random.default_rng(5)), SensorNoise(cfg, n, np.random.default_rng(5))
    for _ in range(3):
        m = a.measure(pos, vel, rot, om, arm, arm_rate, l_ex, l_g)
        z = b.draw()
        b._next -= 1  # apply() below takes the same draw
        p, v, r, w, t = b.apply(pos, vel, rot, om, arm)
        np.testing.assert_allclose(m[:, M_ARM_RATE], arm_rate + z[:, Z_ARM_RATE], atol=1e-12)
        nozzle = p + np.einsum("nij,nj->ni", r, np.c_[-l_g * np.sin(t), np.zeros(n), -l_ex - l_g * np.cos(t)])
        np.testing.assert_allclose(m[:, 0:3], p, atol=1e-12)
        np.testing.assert_allclose(m[:, 3:6], v, atol=1e-12)
        np.testing.assert_allclose(m[:, 6:15].reshape(n, 3, 3), r, atol=1e-12)
        np.testing.assert_allclose(m[:, 15:18], w, atol=1e-12)
        np.testing.assert_allclose(m[:, 18], t, atol=1e-12)
        np.testing.assert_allclose(m[:, 19:22], nozzle, atol=1e-12)


def test_the_arm_rate_is_measured_with_its_own_noise() -> None:
    """The joint rate the agents observe carries ``arm_rate_std`` of white noise (the noisy
    scenario sets it); with it at zero the measured rate is exact."""
    n = 20000
    z3, arm = np.zeros((n, 3)), np.zeros(n)
    rot = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    rate = np.full(n, 0.3)
    noisy = SensorNoise(NoiseConfig(arm_rate_std=0.05), n, np.random.default_rng(2))
    assert noisy.enabled
    m = noisy.measure(z3, z3, rot, z3, arm, rate, 0.25, 0.2)
    assert (m[:, M_ARM_RATE] - 0.3).std() == pytest.approx(0.05, rel=0.05)
    np.testing.assert_allclose(m[:, M_ARM], 0.0)  # only the rate is noisy
    exact = SensorNoise(NoiseConfig(position_std=0.01), n, np.random.default_rng(2))
    np.testing.assert_allclose(exact.measure(z3, z3, rot, z3, arm, rate, 0.25, 0.2)[:, M_ARM_RATE], 0.3)
    from aerial_print_env.config import load_config

    assert load_config("noisy").scenario.noise.arm_rate_std > 0


def test_normals_take_what_successive_steps_and_draws_take() -> None:
    """``Wind.normals(k)`` and ``SensorNoise.normals(k)`` (the batched world's) consume the seeded draws
    exactly as k steps or draws would, across the blocks drawn ahead."""
    cfg = WindConfig(gust_model="ou", gust_std=(1.0, 0.5, 0.2))
    a, b = Wind(cfg, 1, np.random.default_rng(3)), Wind(cfg, 1, np.random.default_rng(3))
    noise = NoiseConfig(position_std=0.01, velocity_std=0.02, attitude_std=0.003, angular_velocity_std=0.01,
                        arm_angle_std=0.002, arm_rate_std=0.01)
    na, nb = SensorNoise(noise, 1, np.random.default_rng(4)), SensorNoise(noise, 1, np.random.default_rng(4))
    for k in [3, 7, 1, 500, 2, 1000, 5]:  # past the block ends
        mine = a.normals(k)
        theirs = np.stack([b._normals() for _ in range(k)])
        np.testing.assert_array_equal(mine, theirs)
        np.testing.assert_array_equal(na.normals(k) * na.std, np.stack([nb.draw() for _ in range(k)]))
    a.step(0.01)
    b.step(0.01)
    np.testing.assert_array_equal(a.velocity(), b.velocity())
