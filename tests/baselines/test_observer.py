"""The nozzle disturbance observer (se3_dob): reads the env's named layout, and cancels the wind's offset."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import aerial_print_env  # noqa: F401  (registers AerialPrint-v0)
from aerial_print_env.envs.small_world import small_world_kwargs
from aerial_print_env.evaluation.controllers import OBSERVER_ENV, ControllerSpec, make_actor
from aerial_print_env.evaluation.runner import run_episode


def env_for(tmp_path, rotor_drag: bool = False, **env) -> gym.Env:
    kw = small_world_kwargs(env={"cache_dir": str(tmp_path), "start": "segment", "max_episode_s": 4.0,
                                 "policy_rate_hz": 10.0, "residual_position": 0.008, **OBSERVER_ENV, **env},
                            scenario={"aero": {"rotor_drag": rotor_drag}})
    return gym.make("AerialPrint-v0", scenario="disturbed", **kw)


def test_the_observer_needs_the_filtered_error(tmp_path) -> None:
    env = env_for(tmp_path, error_filter_s=0.0)
    with pytest.raises(ValueError, match="error_filter_s"):
        make_actor(ControllerSpec("se3_dob", observer=True), env.action_space, env.unwrapped.config.env)
    with pytest.raises(ValueError, match="cannot be combined"):
        ControllerSpec("x", observer=True, policy="p.zip")


def _rms(env, spec: ControllerSpec) -> tuple[float, float]:
    actor = make_actor(spec, env.action_space, env.unwrapped.config.env)
    runs = [run_episode(env, actor, s) for s in (11, 12)]
    return float(np.mean([r["rms_mm"] for r in runs])), float(np.mean([r["within_1mm"] for r in runs]))


def test_the_observer_removes_most_of_a_wind_offset_within_its_reach(tmp_path) -> None:
    """Without the rotor drag (sim.aero) the disturbed wind shifts the nozzle by ~1.5 mm, well within
    the observer's 8 mm reach (``residual_position``): it removes most of it."""
    env = env_for(tmp_path, rotor_drag=False)
    se3, se3_in = _rms(env, ControllerSpec("se3"))
    dob, dob_in = _rms(env, ControllerSpec("se3_dob", observer=True))
    assert dob < 0.8 * se3 and dob_in > se3_in


def test_the_observer_saturates_on_the_rotor_drags_larger_offset(tmp_path) -> None:
    """With the rotor drag (``scenario.aero.rotor_drag``, on in windy) the disturbed wind's offset
    exceeds the 8 mm reach: the observer still lowers it, by at most that reach."""
    env = env_for(tmp_path, rotor_drag=True)
    se3, _ = _rms(env, ControllerSpec("se3"))
    dob, _ = _rms(env, ControllerSpec("se3_dob", observer=True))
    assert se3 > 8.0 and se3 - 8.0 - 1.0 < dob < se3


def test_the_force_observer_needs_its_field(tmp_path) -> None:
    env = env_for(tmp_path)
    with pytest.raises(ValueError, match="observe_disturbance"):
        make_actor(ControllerSpec("se3_fob", observer=True, feed_forward=True), env.action_space,
                   env.unwrapped.config.env)
    with pytest.raises(ValueError, match="needs the observer"):
        ControllerSpec("x", feed_forward=True)


def test_the_force_fed_forward_lowers_the_observers_error_in_gusts(tmp_path) -> None:
    """In the disturbed gusts (no rotor drag: within the observer's reach) feeding the last tick's
    force forward lowers what the 1 s nozzle filter alone leaves (baselines/results: -20 %)."""
    from aerial_print_env.evaluation.controllers import FEED_FORWARD_ENV

    dob, _ = _rms(env_for(tmp_path), ControllerSpec("se3_dob", observer=True))
    fob, _ = _rms(env_for(tmp_path, residual_acceleration=0.1, **FEED_FORWARD_ENV),
                  ControllerSpec("se3_fob", observer=True, feed_forward=True))
    assert fob < 0.95 * dob, (dob, fob)
