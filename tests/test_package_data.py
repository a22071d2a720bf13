"""The package's data: what a plain wheel install needs, found with importlib.resources."""

from __future__ import annotations

from pathlib import Path

from aerial_print_env.data import (CONFIG_DIR, EVAL_CONFIG, HELD_OUT_RESULTS, SHIPPED_POLICY, config_names,
                                   named_config)
from aerial_print_env.config import load_config
from aerial_print_env.evaluation.policy import resolve_policy_path

ROOT = Path(__file__).resolve().parents[1]


def test_configs_scenarios_protocol_and_policy_are_package_data() -> None:
    assert {"dome", "shelter", "nominal", "disturbed", "noisy"} <= set(config_names())
    assert EVAL_CONFIG.is_file() and SHIPPED_POLICY.is_file() and HELD_OUT_RESULTS.is_file()
    assert SHIPPED_POLICY.with_suffix(".residual.json").is_file()
    assert (SHIPPED_POLICY.parent / "residual_ppo_generalist.vecnormalize.pkl").is_file()
    assert Path(str(CONFIG_DIR)).is_relative_to(ROOT / "aerial_print_env")


def test_a_config_by_name_and_the_shipped_policy_by_name() -> None:
    assert named_config("nope") is None
    assert load_config("dome") == load_config(CONFIG_DIR / "dome.yaml")
    assert resolve_policy_path("default") == SHIPPED_POLICY


def test_the_checkout_links_to_the_package_data() -> None:
    """``configs/``, ``baselines/configs/eval.yaml`` and ``baselines/policies`` are the same files."""
    assert (ROOT / "configs" / "dome.yaml").resolve() == (CONFIG_DIR / "dome.yaml").resolve()
    assert (ROOT / "baselines" / "configs" / "eval.yaml").resolve() == EVAL_CONFIG.resolve()
    assert (ROOT / "baselines" / "policies" / SHIPPED_POLICY.name).resolve() == SHIPPED_POLICY.resolve()
    assert HELD_OUT_RESULTS.resolve() == (ROOT / "baselines" / "results" / "results.md").resolve()


def test_the_wheel_lists_the_data(tmp_path) -> None:
    """The package-data patterns of pyproject.toml cover every data file."""
    import tomllib

    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"][
        "aerial_print_env"]
    pkg = ROOT / "aerial_print_env"
    covered = {p.resolve() for pat in patterns for p in pkg.glob(pat)}
    data = [p for p in (pkg / "data").rglob("*") if p.is_file() and p.suffix != ".py" and "__pycache__" not in p.parts]
    assert data and all(p.resolve() in covered for p in data)
