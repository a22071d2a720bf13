"""Named scenarios (``configs/<name>.yaml``) and the environment keyword arguments that select them."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..config import CONFIG_DIR, ConfigError

SCENARIOS: tuple[str, ...] = ("nominal", "disturbed", "noisy")  # what an evaluation runs by default
#: every shipped scenario (``--scenario NAME``): the defaults and ``windy`` (a 5 m/s gusty breeze)
ALL_SCENARIOS: tuple[str, ...] = (*SCENARIOS, "windy")


def scenario_path(scenario: str) -> Path:
    """The YAML file of a named scenario, or the path itself if ``scenario`` is a file."""
    p = Path(scenario)
    if p.suffix in (".yaml", ".yml") and p.is_file():
        return p
    path = CONFIG_DIR / f"{scenario}.yaml"
    if not path.is_file():
        known = sorted(f.stem for f in CONFIG_DIR.glob("*.yaml")) if CONFIG_DIR.is_dir() else []
        raise ConfigError(f"unknown scenario {scenario!r}: no {path} (known: {', '.join(known) or 'none'})")
    return path


def scenario_name(scenario: str) -> str:
    """A short name for tables: the stem of a scenario file, or the name itself."""
    return Path(scenario).stem if scenario.endswith((".yaml", ".yml")) else scenario


def env_kwargs(scenario: str, ki: float | None = None, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """Keyword arguments for ``gym.make``/``parallel_env``: the scenario, an integral gain, extras.

    The envs take ``scenario=`` as a name of ``configs/`` or a YAML path, ``overrides=`` as a nested
    mapping of config sections (``aerial_print_env.envs.common.resolve_config``).
    """
    kwargs: dict[str, Any] = {"scenario": str(scenario_path(scenario))}
    if ki is not None:
        kwargs["overrides"] = {"flight": {"ki": float(ki)}}
    if extra:
        for k, v in extra.items():
            if k == "overrides" and "overrides" in kwargs:
                from ..config.schema import merge

                kwargs["overrides"] = merge(kwargs["overrides"], v)
            else:
                kwargs[k] = v
    return kwargs
