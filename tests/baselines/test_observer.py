"""The nozzle disturbance observer (se3_dob): reads the env's named layout, and cancels the wind's offset."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import aerial_print_env  # noqa: F401  (registers AerialPrint-v0)
from aerial_print_env.envs.small_world import small_world_kwargs
from aerial_print_env.evaluation.controllers import OBSERVER_ENV, ControllerSpec, make_actor
from aerial_print_env.evaluation.runner import run_episode


def env_for(tmp_path, **env) -> gym.Env:
    kw = small_world_kwargs(env={"cache_dir": str(tmp_path), "start": "segment", "max_episode_s": 4.0,
                                 "policy_rate_hz": 10.0, "residual_position": 0.008, **OBSERVER_ENV, **env})
    return gym.make("AerialPrint-v0", scenario="disturbed", **kw)


def test_the_observer_needs_the_filtered_error(tmp_path) -> None:
    env = env_for(tmp_path, error_filter_s=0.0)
    with pytest.raises(ValueError, match="error_filter_s"):
        make_actor(ControllerSpec("se3_dob", observer=True), env.action_space, env.unwrapped.config.env)
    with pytest.raises(ValueError, match="cannot be combined"):
        ControllerSpec("x", observer=True, policy="p.zip")


def test_the_observer_removes_most_of_the_wind_offset(tmp_path) -> None:
    env = env_for(tmp_path)
    dob = make_actor(ControllerSpec("se3_dob", observer=True), env.action_space, env.unwrapped.config.env)
    zero = make_actor(ControllerSpec("se3"), env.action_space)
    se3 = [run_episode(env, zero, s) for s in (11, 12)]
    obs = [run_episode(env, dob, s) for s in (11, 12)]
    assert np.mean([r["rms_mm"] for r in obs]) < 0.8 * np.mean([r["rms_mm"] for r in se3])
    assert np.mean([r["within_1mm"] for r in obs]) > np.mean([r["within_1mm"] for r in se3])
