"""AerialPrint-v0: registration, Gymnasium and SB3 env checkers, start options, caps, determinism."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import aerial_print_env  # noqa: F401  (registers AerialPrint-v0)
from aerial_print_env.envs.single import AerialPrintEnv
from aerial_print_env.envs.small_world import small_world_kwargs


def make(kwargs, **env) -> gym.Env:
    return gym.make("AerialPrint-v0", **kwargs(**env))


def test_gymnasium_env_checker(kwargs) -> None:
    from gymnasium.utils.env_checker import check_env

    env = AerialPrintEnv(**kwargs(start="segment", max_episode_s=2.0))
    check_env(env, skip_render_check=True)


def test_sb3_env_checker(kwargs) -> None:
    from stable_baselines3.common.env_checker import check_env

    env = AerialPrintEnv(**kwargs(start="layer", max_episode_s=2.0))
    check_env(env, warn=True)


def test_make_without_importing_us(cache: str) -> None:
    code = (
        "import gymnasium as gym, sys\n"
        "from aerial_print_env.envs.small_world import small_world_kwargs\n"
        "assert 'aerial_print_env.envs.single' not in sys.modules\n"
        f"env = gym.make('aerial_print_env:AerialPrint-v0', **small_world_kwargs(env={{'cache_dir': {cache!r}}}))\n"
        "obs, info = env.reset(seed=0)\n"
        "print(obs.shape)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "(43,)"


def test_default_mode_is_residual_and_dt(kwargs) -> None:
    env = make(kwargs)
    assert env.unwrapped.config.env.control_mode == "residual"
    assert env.unwrapped.dt == pytest.approx(0.02)
    assert env.action_space.shape == (6,)


@pytest.mark.parametrize("start", ["beginning", "layer", "segment"])
def test_start_options_and_cap(kwargs, start: str) -> None:
    env = make(kwargs, start=start, max_episode_s=1.0)
    obs, info = env.reset(seed=4)
    assert info["phase"] == "print"
    steps, done = 0, False
    while not done:
        obs, r, term, trunc, info = env.step(np.zeros(6, np.float32))
        steps += 1
        done = term or trunc
    assert steps <= 50 and "metrics" in info
    if start == "beginning":
        assert info["segment"] <= 1  # still descending to the first point after 1 s


def test_random_starts_differ_by_seed(kwargs) -> None:
    env = make(kwargs, start="segment", max_episode_s=0.5)
    starts = {env.reset(seed=s)[1]["segment"] for s in range(8)}
    assert len(starts) > 1


def test_same_seed_same_episode(kwargs) -> None:
    runs = []
    for _ in range(2):
        env = make(kwargs, start="segment", max_episode_s=1.0, **{})
        obs, _ = env.reset(seed=9)
        env.action_space.seed(9)
        traj = [obs]
        for _ in range(20):
            obs, r, *_ = env.step(env.action_space.sample())
            traj.append(obs)
        runs.append(np.array(traj))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_a_whole_chunk_terminates_with_metrics(kwargs) -> None:
    env = make(kwargs, chunk=0)
    env.reset(seed=0)
    done, steps = False, 0
    while not done:
        _, _, term, trunc, info = env.step(np.zeros(6, np.float32))
        done, steps = term or trunc, steps + 1
    assert term and not trunc and info["failure"] == ""
    m = info["metrics"]
    assert m["coverage"] > 0.95 and m["material_ratio"] == pytest.approx(1.0, rel=1e-6)


def test_bad_action_is_refused(kwargs) -> None:
    env = make(kwargs)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.full(6, np.nan, np.float32))
    with pytest.raises(ValueError, match="outside"):
        env.step(np.full(6, 1.5, np.float32))


def test_render(kwargs) -> None:
    env = gym.make("AerialPrint-v0", render_mode="rgb_array", **kwargs(render_width=96, render_height=64))
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (64, 96, 3) and img.std() > 5


def test_memory_fields_extend_the_observation(kwargs) -> None:
    base = make(kwargs, start="segment", max_episode_s=1.0)
    env = make(kwargs, start="segment", max_episode_s=1.0, error_filter_s=0.5, observe_previous_action=True)
    assert env.observation_space.shape[0] == base.observation_space.shape[0] + 9
    obs0, _ = env.reset(seed=3)
    ref0, _ = base.reset(seed=3)
    np.testing.assert_array_equal(obs0[:-9], ref0)
    assert not obs0[-9:].any()  # the episode starts on the reference, with no previous action
    action = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6], np.float32)
    obs, *_ = env.step(action)
    np.testing.assert_allclose(obs[-6:], action, rtol=1e-6)
    u = env.unwrapped
    alpha = 1.0 - np.exp(-u.dt / 0.5)
    err = u.sim.measured.nozzle[0] - u.sim.reference_nozzle()[0]
    expect = u.sim.measured.rotation[0].T @ (alpha * err)
    np.testing.assert_allclose(obs[-9:-6], expect, rtol=1e-4, atol=1e-9)
    env.reset(seed=3)
    assert not env.unwrapped.memory.error.any() and not env.unwrapped.memory.action.any()


def test_memory_fields_leave_the_rollout_unchanged(kwargs) -> None:
    trajs = []
    for extra in ({}, {"error_filter_s": 0.3, "observe_previous_action": True}):
        env = make(kwargs, start="segment", max_episode_s=0.5, **extra)
        env.reset(seed=5)
        rng = np.random.default_rng(0)
        for _ in range(10):
            env.step(rng.uniform(-1, 1, 6).astype(np.float32))
        trajs.append(env.unwrapped.sim.pos.copy())
    np.testing.assert_array_equal(trajs[0], trajs[1])


def test_memory_fields_need_a_memory(kwargs) -> None:
    from aerial_print_env.config import ConfigError
    from aerial_print_env.envs.observation import observations

    env = make(kwargs, error_filter_s=0.5)
    env.reset(seed=0)
    u = env.unwrapped
    with pytest.raises(ConfigError, match="error_filter_s"):
        observations(u.sim, u.config.env, np.array([0]))


def test_the_residual_default_holds_whichever_way_the_env_settings_come(cache) -> None:
    """An ``env=`` section without control_mode keeps this env's residual default (a classical env
    would ignore every action); a config that names classical keeps it."""
    from aerial_print_env.envs.small_world import stacked_plan

    base = small_world_kwargs()
    plan, overrides = base["plan"], base["overrides"]
    env = AerialPrintEnv(plan=plan, overrides=overrides, env={"cache_dir": cache})
    assert env.config.env.control_mode == "residual"
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.full(6, np.nan))
    classical = AerialPrintEnv(plan=stacked_plan(), config={**overrides, "env": {"control_mode": "classical",
                                                                                "cache_dir": cache}})
    assert classical.config.env.control_mode == "classical"


def test_a_finished_episode_refuses_to_step(kwargs) -> None:
    env = AerialPrintEnv(**kwargs(start="segment", max_episode_s=0.2))
    env.reset(seed=0)
    done = False
    while not done:
        _, _, term, trunc, _ = env.step(np.zeros(6, np.float32))
        done = term or trunc
    with pytest.raises(RuntimeError, match="after the episode ended"):
        env.step(np.zeros(6, np.float32))
    env.reset(seed=1)
    env.step(np.zeros(6, np.float32))  # a new episode steps again


@pytest.mark.parametrize("options, error, message", [
    ({"chunks": 0}, ValueError, "unknown reset option 'chunks'"),
    ({"chunk": 1.7}, TypeError, "chunk must be an integer, got 1.7"),
    ({"chunk": True}, TypeError, "chunk must be an integer, got True"),
    ({"scenario": "noisy"}, ValueError, "scenario='noisy' needs env.scenarios"),
    ({"chunk": 0, "row": -1}, ValueError, "row=-1 is outside chunk 0's track"),
    ({"chunk": 0, "row": 10 ** 6}, ValueError, "row=1000000 is outside chunk 0's track"),
])
def test_bad_reset_options_are_refused_by_name(kwargs, options, error, message) -> None:
    env = AerialPrintEnv(**kwargs())
    with pytest.raises(error, match=message):
        env.reset(seed=0, options=options)


def test_a_repeated_start_resets_as_a_fresh_env_does(kwargs) -> None:
    """A reset on a start met before keeps nothing of the earlier episodes: the same tanks, parts
    printed before, support map and episode as a fresh env's reset there, step for step (a chunk
    above another, mid-way, so that the parts below and its own first segments are laid)."""
    kw = kwargs(start="segment", max_episode_s=0.4)
    probe = AerialPrintEnv(**kw)
    cid = max(probe.chunk_ids, key=lambda c: len(probe._below(c)))
    rows = len(probe.assets.tracks[cid].rows)
    options = {"chunk": cid, "row": rows // 2}
    warm = AerialPrintEnv(**kw)
    for other in ({"chunk": cid, "row": rows // 3}, options, {"chunk": cid, "row": rows // 4}):
        warm.reset(seed=1, options=other)  # earlier episodes (the second start is the one repeated)
    action = np.full(6, 0.1, np.float32)
    runs = []
    for env in (warm, AerialPrintEnv(**kw)):
        obs, _ = env.reset(seed=2, options=options)
        sim = env.sim
        k = int(sim.support.used[0])
        state = (sim.material.copy(), sim.deposition.count, sim.support.tiles.copy(), sim.support.lo[:k].copy(),
                 sim.support.hi[:k].copy(), sim.support.count[:k].copy())
        steps = [env.step(action)[:2] for _ in range(10)]
        runs.append((obs, state, steps, sim.deposition.drop.copy()))
    (obs_a, state_a, steps_a, drop_a), (obs_b, state_b, steps_b, drop_b) = runs
    assert state_a[1] > 0 and len(probe._below(cid)) > 0  # parts were laid before the episode
    np.testing.assert_array_equal(obs_a, obs_b)
    for a, b in zip(state_a, state_b):
        np.testing.assert_array_equal(a, b)
    for (oa, ra), (ob, rb) in zip(steps_a, steps_b):
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb
    np.testing.assert_array_equal(drop_a, drop_b)
