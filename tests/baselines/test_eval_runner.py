"""The evaluation loop on a toy env: tables kept current, integral rival, policies, Ctrl-C."""

import json

import numpy as np
import pytest
from .baselines_toy_env import ToyPrintEnv

from aerial_print_env.evaluation.config import load_eval_config
from aerial_print_env.evaluation.controllers import ControllerSpec, classical_controllers
from aerial_print_env.evaluation.runner import evaluate, run_episode
from aerial_print_env.config import ConfigError


def toy_maker(scenario, spec):
    push = {"nominal": 0.1, "disturbed": 0.8, "noisy": 1.2}[scenario]
    return ToyPrintEnv(push=push, overrides={"flight": {"ki": spec.ki}})


def _cfg(**kw):
    return load_eval_config(None, {"seeds": [1, 2, 3], "ki": 2.0, **kw})


def test_classical_pair_on_the_default_scenarios(tmp_path):
    res = evaluate(classical_controllers(2.0, observer=False), _cfg(), tmp_path, maker=toy_maker, progress=False)
    data = json.loads((tmp_path / "results.json").read_text())
    assert {(c["controller"], c["scenario"]) for c in data["results"]} == {
        (c, s) for c in ("se3", "se3_integral") for s in ("nominal", "disturbed", "noisy")}
    assert all(c["seeds"] == [1, 2, 3] for c in data["results"])
    # the integral action removes the toy's steady push
    assert res.mean("se3_integral", "disturbed", "rms_mm") < res.mean("se3", "disturbed", "rms_mm")
    assert res.mean("se3", "nominal", "rms_mm") < res.mean("se3", "disturbed", "rms_mm")
    assert (tmp_path / "results.md").read_text().count("| `se3") == 6


def test_same_seed_same_episode():
    env = ToyPrintEnv()
    zero = lambda obs: np.zeros(1, np.float32)  # noqa: E731
    assert run_episode(env, zero, 5) == run_episode(env, zero, 5)
    assert run_episode(env, zero, 5) != run_episode(env, zero, 6)


def test_parallel_workers_give_the_same_table(tmp_path):
    a = evaluate(classical_controllers(2.0, observer=False), _cfg(), tmp_path / "a", maker=toy_maker, progress=False)
    b = evaluate(classical_controllers(2.0, observer=False), _cfg(workers=2), tmp_path / "b", maker=toy_maker,
                 progress=False)
    assert a.to_json()["results"] == b.to_json()["results"]


def test_ctrl_c_keeps_the_finished_episodes(tmp_path):
    calls = {"n": 0}

    def maker(scenario, spec):
        env = toy_maker(scenario, spec)
        step = env.step

        def interrupting(action):
            calls["n"] += 1
            if calls["n"] > 20 * 4:  # four whole episodes, then Ctrl-C
                raise KeyboardInterrupt
            return step(action)

        env.step = interrupting
        return env

    with pytest.raises(KeyboardInterrupt):
        evaluate([ControllerSpec("se3")], _cfg(seeds=[1, 2, 3, 4, 5, 6]), tmp_path, maker=maker, progress=False)
    data = json.loads((tmp_path / "results.json").read_text())
    assert data["meta"]["interrupted"] is True
    assert data["results"][0]["seeds"] == [1, 2, 3, 4]


def test_duplicate_controller_names_are_refused(tmp_path):
    with pytest.raises(ValueError, match="unique"):
        evaluate([ControllerSpec("a"), ControllerSpec("a")], _cfg(), tmp_path, maker=toy_maker, progress=False)


@pytest.mark.parametrize("bad", [{"seeds": []}, {"seeds": [1, 1]}, {"scenarios": []}, {"ki": 0.0},
                                 {"workers": 0}, {"nope": 1}])
def test_bad_eval_config_names_the_key(bad):
    with pytest.raises(ConfigError, match=next(iter(bad))):
        load_eval_config(None, bad)


def test_a_policys_base_and_filter_apply_to_it_alone(tmp_path):
    """A policy trained on the observer base with a filtered residual is evaluated so; the classical
    controllers compared with it keep their own law (no base, no filter) in its other settings."""
    from aerial_print_env.envs.small_world import small_world_kwargs
    from aerial_print_env.evaluation.runner import GymEnvMaker, env_config_of, shared_env_settings

    policy = tmp_path / "gen.zip"
    policy.write_bytes(b"")
    (tmp_path / "gen.residual.json").write_text(json.dumps({
        "residual_acceleration": 0.1, "residual_position": 0.008, "policy_rate_hz": 10.0,
        "error_filter_s": 1.0, "error_filter_reference": "commanded", "observe_previous_action": True,
        "residual_base": "observer", "residual_filter_s": 0.2}))
    specs = [ControllerSpec("se3"), ControllerSpec("se3_dob", observer=True),
             ControllerSpec("residual", policy=str(policy))]
    shared = shared_env_settings(specs)
    assert shared["residual_base"] == "observer" and shared["residual_filter_s"] == 0.2
    make = GymEnvMaker("AerialPrint-v0", extra=small_world_kwargs(env={"cache_dir": str(tmp_path / "cache")}),
                       shared=shared)
    cfgs = {s.name: env_config_of(make("nominal", s)) for s in specs}
    assert (cfgs["residual"].residual_base, cfgs["residual"].residual_filter_s) == ("observer", 0.2)
    for name in ("se3", "se3_dob"):
        assert (cfgs[name].residual_base, cfgs[name].residual_filter_s) == ("none", 0.0)
        assert cfgs[name].policy_rate_hz == 10.0 and cfgs[name].residual_position == 0.008  # the policy's world
