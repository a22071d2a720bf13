"""Residual training plumbing: config, a short run, save, reload, evaluate, Ctrl-C."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from .baselines_toy_env import ToyPrintEnv

from aerial_print_env.config import ConfigError
from aerial_print_env.evaluation.config import load_eval_config
from aerial_print_env.evaluation.controllers import ControllerSpec
from aerial_print_env.evaluation.runner import evaluate
from aerial_print_env.config.schema import parse_override
from aerial_print_env.training.config import load_train_config
from aerial_print_env.evaluation.policy import load_policy, resolve_policy_path, stats_path
from aerial_print_env.training.train import train

ROOT = Path(__file__).resolve().parents[2]
TINY = {"scenario": "", "total_timesteps": 256, "n_envs": 2, "vec_env": "dummy", "eval_freq": 128,
        "n_eval_episodes": 1, "checkpoint_freq": 128, "tensorboard": False,
        "ppo": {"n_steps": 64, "batch_size": 32, "n_epochs": 2}, "net_arch": [16, 16]}


class ToyFactory:
    def __call__(self):
        return ToyPrintEnv(push=0.8)


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_train_save_reload_evaluate(tmp_path, algo):
    cfg = load_train_config(None, {**TINY, "algo": algo, "sac": {"learning_starts": 64, "batch_size": 32}})
    result = train(cfg, tmp_path / "run", env_factory=ToyFactory(), progress=False)
    assert result.timesteps >= 256 and not result.interrupted
    for name in ("policy.zip", "policy.vecnormalize.pkl", "config.yaml", "progress.csv", "train_result.json",
                 "training_curve.png"):
        assert (tmp_path / "run" / name).is_file(), name
    assert list((tmp_path / "run" / "checkpoints").glob("*.zip"))
    assert (tmp_path / "run" / "eval" / "evaluations.npz").is_file()
    assert load_policy(tmp_path / "run" / "best" / "best_model.zip").obs_rms is not None

    policy = load_policy(tmp_path / "run")
    obs = np.array([0.1, 0.7], np.float32)
    action = policy(obs)
    assert action.shape == (1,) and np.all(np.abs(action) <= 1.0)
    assert np.array_equal(action, policy(obs)), "deterministic"
    assert policy(np.stack([obs, obs])).shape == (2, 1)

    res = evaluate([ControllerSpec("se3"), ControllerSpec("residual", policy=str(result.policy_path))],
                   load_eval_config(None, {"seeds": [1, 2], "scenarios": ["disturbed"]}),
                   tmp_path / "eval", maker=lambda s, c: ToyPrintEnv(push=0.8), progress=False)
    assert res.cells[("residual", "disturbed")].seeds == [1, 2]


def test_normalisation_stats_are_applied_on_reload(tmp_path):
    cfg = load_train_config(None, TINY)
    train(cfg, tmp_path, env_factory=ToyFactory(), progress=False)
    policy = load_policy(tmp_path / "policy.zip")
    assert policy.obs_rms is not None
    obs = np.array([0.05, 0.8], np.float32)
    expected, _ = policy.model.predict(policy.normalize(obs), deterministic=True)
    assert policy.actor is not None  # numpy inference, float64: equal to predict's float32 to rounding
    np.testing.assert_allclose(policy(obs), expected, atol=1e-6)
    assert not np.allclose(policy.normalize(obs), obs)


def test_subprocess_envs_train_on_pendulum(tmp_path):
    cfg = load_train_config(None, {**TINY, "env_id": "Pendulum-v1", "vec_env": "subproc", "eval_freq": 0,
                                   "checkpoint_freq": 0})
    result = train(cfg, tmp_path, progress=False)
    assert result.timesteps >= 256 and result.steps_per_s > 0


def test_missing_policy_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="no policy"):
        resolve_policy_path(tmp_path / "nothing.zip")
    assert stats_path("a/b/policy.zip") == Path("a/b/policy.vecnormalize.pkl")


@pytest.mark.parametrize("bad,key", [({"algo": "dqn"}, "algo"), ({"ppo": {"n_steps": 1}}, "ppo.n_steps"),
                                     ({"learning_rate": 1}, "learning_rate"), ({"n_envs": 0}, "n_envs"),
                                     ({"ppo": {"batch_size": 4096}, "n_envs": 1}, "batch_size")])
def test_bad_train_config_names_the_key(bad, key):
    with pytest.raises(ConfigError, match=key):
        load_train_config(None, bad)


def test_shipped_configs_load():
    for name in ("ppo", "sac", "ci"):
        cfg = load_train_config(ROOT / "baselines" / "configs" / f"{name}.yaml")
        assert cfg.algo in ("ppo", "sac")
    assert load_train_config(ROOT / "baselines" / "configs" / "sac.yaml").algo == "sac"


def test_override_parsing():
    assert parse_override("ppo.n_steps=256") == {"ppo": {"n_steps": 256}}
    assert parse_override("net_arch=[32, 32]") == {"net_arch": [32, 32]}
    with pytest.raises(ConfigError):
        parse_override("n_steps")


@pytest.mark.parametrize("how", ["ctrl-c", "sigterm"])
def test_ctrl_c_saves_the_latest_policy(tmp_path, how):
    run = tmp_path / "run"
    cmd = [sys.executable, str(ROOT / "baselines" / "train_residual.py"), "--out", str(run), "--no-progress",
           "--set", "env_id=Pendulum-v1", "--set", "scenario=", "--set", "vec_env=subproc",
           "--set", "total_timesteps=10000000", "--set", "eval_freq=0", "--set", "checkpoint_freq=0",
           "--set", "tensorboard=false", "--set", "ppo.n_steps=64", "--set", "ppo.batch_size=64"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.time() + 60
    while not (run / "progress.csv").is_file() or (run / "progress.csv").stat().st_size == 0:
        assert proc.poll() is None, proc.stderr.read()
        assert time.time() < deadline, "training did not start"
        time.sleep(0.2)
    if how == "ctrl-c":
        os.killpg(proc.pid, signal.SIGINT)  # like a terminal's Ctrl-C: the whole group
    else:
        proc.send_signal(signal.SIGTERM)  # like kill PID
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert (run / "policy.zip").is_file() and (run / "policy.vecnormalize.pkl").is_file()
    assert json.loads((run / "train_result.json").read_text())["interrupted"] is True


def test_target_check_compares_with_the_zero_residual(tmp_path):
    cfg = load_train_config(None, {**TINY, "target_freq": 128, "target_seeds": [5, 6], "eval_freq": 0})
    result = train(cfg, tmp_path, env_factory=ToyFactory(), progress=False)
    rows = (tmp_path / "target.csv").read_text().splitlines()
    assert rows[0].startswith("timesteps,wall_s,rms_mm,baseline_rms_mm,rms_ratio")
    assert len(rows) >= 3
    assert result.final_rms_ratio is not None and result.final_rms_ratio > 0
    base = float(rows[1].split(",")[3])
    zero = lambda obs: np.zeros(1, np.float32)  # noqa: E731
    from aerial_print_env.evaluation.runner import run_episode
    expected = np.mean([run_episode(ToyPrintEnv(push=0.8), zero, s)["rms_mm"] for s in (5, 6)])
    assert base == pytest.approx(expected, rel=1e-5)
    # the setup before the check's clock (envs, model, the base's check) is counted apart, for a fresh start
    assert result.setup_s is not None and 0.0 < result.setup_s < result.wall_time_s + 60.0


class _ScenarioToy(ToyPrintEnv):
    """The toy with a calm world and a pushed one, picked as env.scenarios picks: by reset options."""

    seen: list = []

    def __init__(self):
        super().__init__(push=0.8)

    def reset(self, *, seed=None, options=None):
        _ScenarioToy.seen.append((options or {}).get("scenario"))
        obs, info = super().reset(seed=seed)
        if (options or {}).get("scenario") == "calm":
            self.bias = 0.0
        return obs, info


def test_target_check_flies_its_scenario(tmp_path):
    # a policy trained over a mix of worlds is measured in the one named by target_scenario
    _ScenarioToy.seen = []
    cfg = load_train_config(None, {**TINY, "target_freq": 128, "target_seeds": [5, 6], "eval_freq": 0,
                                   "target_scenario": "calm"})
    train(cfg, tmp_path, env_factory=_ScenarioToy, progress=False)
    assert "calm" in _ScenarioToy.seen
    calm = float((tmp_path / "target.csv").read_text().splitlines()[1].split(",")[3])
    _ScenarioToy.seen = []
    train(load_train_config(None, {**TINY, "target_freq": 128, "target_seeds": [5, 6], "eval_freq": 0}),
          tmp_path / "own", env_factory=_ScenarioToy, progress=False)
    assert "calm" not in _ScenarioToy.seen
    pushed = float((tmp_path / "own" / "target.csv").read_text().splitlines()[1].split(",")[3])
    assert calm < pushed


def test_zero_init_mean_starts_at_the_classical_controller(tmp_path):
    from stable_baselines3.common.vec_env import DummyVecEnv

    from aerial_print_env.training.train import _build_model

    obs = np.random.default_rng(0).normal(size=(16, 2)).astype(np.float32)
    venv = DummyVecEnv([ToyFactory()])
    for zero in (False, True):
        cfg = load_train_config(None, {**TINY, "ppo": {**TINY["ppo"], "zero_init_mean": zero}})
        action, _ = _build_model(cfg, venv).predict(obs, deterministic=True)
        assert np.all(action == 0.0) == zero


def test_sac_zero_init_mean_starts_at_the_classical_controller_with_its_log_std():
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv

    from aerial_print_env.training.train import _build_model

    obs = np.random.default_rng(0).normal(size=(16, 2)).astype(np.float32)
    venv = DummyVecEnv([ToyFactory()])
    for zero in (False, True):
        cfg = load_train_config(None, {**TINY, "algo": "sac", "sac": {"zero_init_mean": zero, "log_std_init": -2.0}})
        model = _build_model(cfg, venv)
        action, _ = model.predict(obs, deterministic=True)
        assert np.all(action == 0.0) == zero
        if zero:
            with torch.no_grad():
                _, log_std, _ = model.policy.actor.get_action_dist_params(torch.as_tensor(obs))
            np.testing.assert_allclose(log_std.numpy(), -2.0)


def test_residual_scales_travel_with_the_policy(tmp_path):
    from aerial_print_env.evaluation.policy import policy_env_overrides, save_policy
    from aerial_print_env.training.train import residual_scales

    cfg = load_train_config(None, {"env_kwargs": {"overrides": {"env": {"residual_position": 0.003,
                                                                        "error_filter_s": 0.7,
                                                                        "error_filter_reference": "commanded",
                                                                        "observe_previous_action": True,
                                                                        "residual_base": "observer",
                                                                        "residual_filter_s": 0.2}}}})
    scales = residual_scales(cfg)
    assert scales == {"residual_acceleration": 2.0, "residual_position": 0.003, "policy_rate_hz": 50.0,
                      "lookahead_points": 5, "lookahead_dt": 0.1, "error_filter_s": 0.7,
                      "error_filter_reference": "commanded", "observe_previous_action": True,
                      "observe_disturbance": False, "residual_base": "observer", "residual_filter_s": 0.2}
    model = train(load_train_config(None, {**TINY, "total_timesteps": 64, "eval_freq": 0, "checkpoint_freq": 0}),
                  tmp_path / "run", env_factory=ToyFactory(), progress=False)
    assert policy_env_overrides(model.policy_path) == {}, "a custom env factory saves no scales"
    from stable_baselines3 import PPO

    saved = save_policy(PPO.load(model.policy_path), None, tmp_path / "scaled.zip", scales)
    assert policy_env_overrides(saved) == scales


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_numpy_actor_matches_predict(algo):
    from stable_baselines3.common.vec_env import DummyVecEnv

    from aerial_print_env.evaluation.policy import numpy_actor
    from aerial_print_env.training.train import _build_model

    venv = DummyVecEnv([ToyFactory()])
    model = _build_model(load_train_config(None, {**TINY, "algo": algo}), venv)
    obs = (np.random.default_rng(1).normal(size=(32, 2)) * 3.0).astype(np.float32)
    expected, _ = model.predict(obs, deterministic=True)
    actor = numpy_actor(model)
    assert actor is not None
    got = actor(obs.astype(np.float64))
    np.testing.assert_allclose(got, expected, atol=1e-5)
    assert np.all(np.abs(got) <= 1.0)


@pytest.mark.parametrize("name, base", [("ppo_generalist.yaml", "force_observer"),
                                        ("ppo_generalist_tick.yaml", "force_observer_tick")])
def test_the_generalist_config_trains_on_drawn_worlds(tmp_path, name: str, base: str):
    """``ppo_generalist.yaml`` and the shipped policy's ``ppo_generalist_tick.yaml`` (scenarios drawn
    per episode, the force-observer base, per step or per tick, and its field, the residual filter,
    the action-rate term) train end to end on the tiny world (the batched env), and the policy keeps
    base, filter and field."""
    import yaml

    from aerial_print_env.envs.small_world import small_world_kwargs
    from aerial_print_env.evaluation.policy import policy_env_overrides
    from aerial_print_env.geometry.plan_io import save_plan

    path = ROOT / "baselines" / "configs" / name
    data = yaml.safe_load(path.read_text())
    env = data["env_kwargs"]["overrides"]["env"]
    assert env["scenarios"] == ["nominal", "noisy", "disturbed"] and env["residual_base"] == base
    over = {**data["env_kwargs"]["overrides"], "env": {**env, "cache_dir": str(tmp_path / "c"), "max_episode_s": 1.0}}
    small = small_world_kwargs(**over)
    plan_dir = tmp_path / "plan"  # a folder, so that the run's config.yaml can name it
    save_plan(small["plan"], plan_dir)
    assert data["batched_procs"] % len(env["scenarios"]) == 0  # one batched worker per scenario of the mix
    cfg = load_train_config(path, {**TINY, "scenario": data["scenario"], "batched": 2, "checkpoint_freq": 0,
                                   "eval_freq": 0, "target_freq": 0, "total_timesteps": 64,
                                   "env_kwargs": {"plan": str(plan_dir), "overrides": small["overrides"]}})
    result = train(cfg, tmp_path / "run", progress=False)
    assert result.timesteps >= 64 and not result.interrupted
    saved = policy_env_overrides(result.policy_path)
    assert saved["residual_base"] == base and saved["residual_filter_s"] == 0.2
    assert saved["observe_disturbance"] and saved["error_filter_reference"] == "setpoint"


def test_a_linear_lr_schedule_falls_to_zero_with_the_budget():
    from stable_baselines3.common.vec_env import DummyVecEnv

    from aerial_print_env.training.train import _build_model

    venv = DummyVecEnv([ToyFactory()])
    lr = TINY["ppo"].get("learning_rate", 3e-4)
    flat = _build_model(load_train_config(None, TINY), venv)
    falling = _build_model(load_train_config(None, {**TINY, "ppo": {**TINY["ppo"], "lr_schedule": "linear"}}), venv)
    assert flat.lr_schedule(0.5) == pytest.approx(lr)
    # progress_remaining runs from 1 at the start to 0 at total_timesteps
    assert [falling.lr_schedule(p) for p in (1.0, 0.5, 0.0)] == pytest.approx([lr, lr / 2, 0.0])
    with pytest.raises(Exception, match="lr_schedule"):
        load_train_config(None, {**TINY, "ppo": {**TINY["ppo"], "lr_schedule": "cosine"}})


def test_a_checkpoint_finds_its_statistics_and_its_runs_settings(tmp_path):
    """SB3 names a checkpoint's statistics ``policy_vecnormalize_<N>_steps.pkl``; a checkpoint or best
    model acts in its run's settings (``RUN/policy.residual.json``)."""
    import shutil

    from aerial_print_env.evaluation.policy import scales_path

    train(load_train_config(None, TINY), tmp_path / "run", env_factory=ToyFactory(), progress=False)
    ckpt = sorted((tmp_path / "run" / "checkpoints").glob("policy_*_steps.zip"))[0]
    assert stats_path(ckpt).is_file() and "vecnormalize" in stats_path(ckpt).name
    assert load_policy(ckpt).obs_rms is not None
    (tmp_path / "run" / "policy.residual.json").write_text(json.dumps({"residual_position": 0.004}))
    assert scales_path(ckpt) == tmp_path / "run" / "policy.residual.json"
    assert scales_path(tmp_path / "run" / "best" / "best_model.zip") == tmp_path / "run" / "policy.residual.json"
    loose = tmp_path / "loose.zip"
    shutil.copyfile(ckpt, loose)
    assert scales_path(loose) == tmp_path / "loose.residual.json"  # outside a run folder: its own only


def test_a_policy_trained_normalised_without_its_statistics_is_refused(tmp_path):
    from stable_baselines3 import PPO

    from aerial_print_env.evaluation.policy import NORMALISED_KEY, save_policy

    train(load_train_config(None, {**TINY, "eval_freq": 0, "checkpoint_freq": 0}), tmp_path / "run",
          env_factory=ToyFactory(), progress=False)
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    norm = VecNormalize(DummyVecEnv([ToyFactory()]))
    model = PPO.load(tmp_path / "run" / "policy.zip")
    saved = save_policy(model, norm, tmp_path / "p.zip", {"residual_position": 0.01})
    assert json.loads((tmp_path / "p.residual.json").read_text())[NORMALISED_KEY] is True
    assert load_policy(saved).obs_rms is not None
    stats_path(saved).unlink()
    with pytest.raises(FileNotFoundError, match="trained on normalised observations, but its statistics"):
        load_policy(saved)


def test_a_policy_of_another_observation_is_refused_before_any_episode(tmp_path):
    from aerial_print_env.evaluation.controllers import make_actor
    from gymnasium import spaces

    train(load_train_config(None, {**TINY, "eval_freq": 0, "checkpoint_freq": 0}), tmp_path / "run",
          env_factory=ToyFactory(), progress=False)
    env = ToyPrintEnv(push=0.8)
    other = spaces.Box(-np.inf, np.inf, (5,), np.float32)
    with pytest.raises(ValueError, match=r"observes shape \(2,\), the env gives \(5,\)"):
        make_actor(ControllerSpec("residual", policy=str(tmp_path / "run")), env.action_space, None, other)


def test_checks_and_checkpoints_must_fall_on_the_same_steps():
    with pytest.raises(ConfigError, match=r"'target_freq' \(100\) must be a multiple of n_envs \(3\)"):
        load_train_config(None, {"n_envs": 3, "target_freq": 100, "checkpoint_freq": 99,
                                 "ppo": {"batch_size": 64}})


def test_the_target_check_writes_exact_steps_and_checks_the_saved_policy(tmp_path):
    """target.csv: steps written exactly (they name checkpoints past a million too), and a final row
    for policy.zip itself, flown after the last update."""
    import csv

    from aerial_print_env.training.train import _GymMaker
    from aerial_print_env.envs.small_world import small_world_kwargs

    kwargs = small_world_kwargs(env={"cache_dir": str(tmp_path / "cache"), "max_episode_s": 0.3,
                                     "start": "segment", "control_mode": "residual"})
    cfg = load_train_config(None, {"scenario": "", "total_timesteps": 128, "n_envs": 2, "vec_env": "dummy",
                                   "eval_freq": 0, "checkpoint_freq": 64, "target_freq": 64, "target_seeds": [1],
                                   "tensorboard": False, "ppo": {"n_steps": 32, "batch_size": 32, "n_epochs": 1},
                                   "net_arch": [8]})
    train(cfg, tmp_path / "run", env_factory=_GymMaker("AerialPrint-v0", kwargs), progress=False)
    with (tmp_path / "run" / "target.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["timesteps"], r["final"]) for r in rows] == [("64", "0"), ("128", "0"), ("128", "1")]
    for r in rows[:-1]:
        assert (tmp_path / "run" / "checkpoints" / f"policy_{r['timesteps']}_steps.zip").is_file()


def test_the_curve_draws_the_runs_own_target_and_base(tmp_path):
    import yaml

    from aerial_print_env.training.curve import _target_reference

    (tmp_path / "config.yaml").write_text(yaml.safe_dump({"target_goal": 0.97, "env_kwargs": {"overrides": {
        "env": {"residual_base": "force_observer"}}}}))
    assert _target_reference(tmp_path) == (0.97, "se3_fob")
    assert _target_reference(tmp_path / "nothing") == (0.8, "SE(3)")
