"""The evaluation's command line: seeds, controllers, config; and one real run on AerialPrint-v0."""

import json

import pytest

from aerial_print_env.cli.main import build_parser, main
from aerial_print_env.config import ConfigError
from aerial_print_env.evaluation.cli_args import config_from_args, controllers_from_args, parse_seeds


def test_parse_seeds():
    assert parse_seeds("1000-1003") == [1000, 1001, 1002, 1003]
    assert parse_seeds("1,5, 9") == [1, 5, 9]
    assert parse_seeds("1-2,7") == [1, 2, 7]
    for bad in ("a", "5-1", "1-", ""):
        with pytest.raises(ConfigError, match="seeds"):
            parse_seeds(bad)


def test_arguments_build_the_protocol_and_controllers(tmp_path):
    args = build_parser().parse_args(["evaluate", "--seeds", "3-4", "--scenario", "disturbed", "--ki", "2.5",
                                      "--set", "workers=1"])
    cfg = config_from_args(args)
    assert cfg.seeds == (3, 4) and cfg.scenarios == ("disturbed",) and cfg.ki == 2.5 and cfg.workers == 1
    names = [(c.name, c.ki, c.observer) for c in controllers_from_args(args, cfg)]
    assert names == [("se3", 0.0, False), ("se3_integral", 2.5, False), ("se3_dob", 0.0, True), ("se3_fob", 0.0, True),
                     ("se3_fob_tick", 0.0, True)]
    args = build_parser().parse_args(["evaluate", "--no-observer", "--no-integral"])
    assert [c.name for c in controllers_from_args(args, config_from_args(args))] == ["se3"]


def test_a_missing_policy_fails_before_any_episode(tmp_path, capsys):
    code = main(["evaluate", "--policy", str(tmp_path / "none.zip"), "--out", str(tmp_path)])
    assert code == 2 and "no policy" in capsys.readouterr().err
    assert not (tmp_path / "results.json").exists()


def test_an_unknown_scenario_is_named(tmp_path, capsys):
    code = main(["evaluate", "--scenario", "stormy", "--no-integral", "--seeds", "1", "--out", str(tmp_path),
                 "--no-progress", "--set", "workers=1"])
    assert code == 2 and "stormy" in capsys.readouterr().err


@pytest.mark.slow
def test_evaluate_runs_on_the_real_env(tmp_path):
    code = main(["evaluate", "--scenario", "nominal", "--seeds", "1000", "--no-integral", "--out", str(tmp_path),
                 "--no-progress", "--set", "workers=1",
                 "--set", "env_kwargs.overrides.env.max_episode_s=1.0"])
    assert code == 0
    data = json.loads((tmp_path / "results.json").read_text())
    cell = data["results"][0]
    assert cell["controller"] == "se3" and cell["seeds"] == [1000]
    assert cell["summary"]["rms_mm"]["mean"] >= 0 and cell["summary"]["crashes"]["mean"] == 0
