"""What both environments share: keyword-argument configuration and the action.

The observation is declared in :mod:`aerial_print_env.envs.observation`, the reward in
:mod:`aerial_print_env.envs.reward`.

Action of one agent (residual mode): Box [-1, 1]^6 (see :class:`~aerial_print_env.config.env.EnvConfig`):
``a[0:3] * residual_acceleration`` is added to the controller's desired acceleration and
``a[3:6] * residual_position`` to its position setpoint (world frame). NaN always raises;
values outside [-1, 1] raise or are clipped, as ``env.action_out_of_bounds`` says.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..config import CONFIG_DIR, Config, ConfigError, load_config
from ..config.env import EnvConfig
from ..config.schema import merge

#: the named layout of one agent's action: residual acceleration (times env.residual_acceleration),
#: then residual position setpoint (times env.residual_position), world frame
ACTION_ACC, ACTION_POS = slice(0, 3), slice(3, 6)
ACTION_DIM = 6
_SECTIONS = {f.name for f in dataclasses.fields(Config)}
_ENV_KEYS = {f.name for f in dataclasses.fields(EnvConfig)}


def is_integer(x: Any) -> bool:
    """Whether ``x`` is an integer (Python's or numpy's), not a bool: for seeds, chunk ids, counts."""
    return isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))


def scenario_overrides(scenario: str) -> dict:
    """The ``scenario`` section of ``configs/<name>.yaml`` (or of a YAML file path)."""
    from ..config.schema import read_yaml

    p = Path(scenario)
    path = p if p.suffix in (".yaml", ".yml") else CONFIG_DIR / f"{scenario}.yaml"
    if not path.is_file():
        known = sorted(f.stem for f in CONFIG_DIR.glob("*.yaml")) if CONFIG_DIR.is_dir() else []
        raise ConfigError(f"unknown scenario {scenario!r}: no {path} (known: {', '.join(known)})")
    data = read_yaml(path)
    return {"scenario": data.get("scenario", {})}


def resolve_config(kwargs: Mapping[str, Any], extra_keys: tuple[str, ...] = ()) -> tuple[Config, dict]:
    """A Config from env keyword arguments, and the non-config keywords (``extra_keys``).

    Accepted: ``config`` (YAML path, mapping or Config), ``overrides`` (nested mapping, applied over
    a named scenario), any top-level config section by name (``fleet={...}``; ``scenario`` may also
    be a name such as ``"disturbed"`` or a YAML path), and any ``env`` setting by its own name
    (``control_mode=``).
    Anything else is refused with a ConfigError naming it.
    """
    kwargs = dict(kwargs)
    extras = {k: kwargs.pop(k) for k in extra_keys if k in kwargs}
    base = kwargs.pop("config", None)
    overrides: dict = {}
    if isinstance(kwargs.get("scenario"), str):  # a named scenario is the base that overrides adjust
        overrides = merge(overrides, scenario_overrides(kwargs.pop("scenario")))
    if "overrides" in kwargs:
        ov = kwargs.pop("overrides")
        if ov is not None and not isinstance(ov, Mapping):
            raise ConfigError(f"keyword 'overrides' must be a mapping, got {ov!r}")
        overrides = merge(overrides, ov or {})
    for key in list(kwargs):
        if key in _SECTIONS:
            overrides = merge(overrides, {key: kwargs.pop(key)})
        elif key in _ENV_KEYS:
            overrides = merge(overrides, {"env": {key: kwargs.pop(key)}})
    if kwargs:
        known = sorted({"config", "overrides", *extra_keys, *_SECTIONS, *_ENV_KEYS})
        raise ConfigError(f"unknown keyword {sorted(kwargs)[0]!r} (known: {', '.join(known)})")
    if isinstance(base, Config):
        from ..config.schema import from_mapping, to_mapping

        cfg = from_mapping(Config, merge(to_mapping(base), overrides)) if overrides else base
    elif isinstance(base, Mapping):
        cfg = load_config(None, merge(dict(base), overrides))
    elif base is None:
        cfg = load_config(None, overrides)
    else:
        cfg = load_config(base, overrides)
    return cfg, extras


def check_action(action: Any, cfg: EnvConfig, agent: str) -> np.ndarray:
    """A validated (6,) float64 action: NaN and wrong shapes raise; out-of-range raises or clips."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != (ACTION_DIM,):
        raise ValueError(f"action of {agent} must have shape ({ACTION_DIM},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action of {agent} holds a non-finite value: {a.tolist()}")
    if np.any(np.abs(a) > 1.0):
        if cfg.action_out_of_bounds == "raise":
            raise ValueError(f"action of {agent} is outside [-1, 1]: {a.tolist()}"
                             " (set env.action_out_of_bounds='clip' to clip instead)")
        a = np.clip(a, -1.0, 1.0)
    return a
