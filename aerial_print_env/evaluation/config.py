"""The evaluation protocol: scenarios, seeds, the integral rival's gain, and the episode window."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..config.schema import ConfigError, bounded, from_mapping, merge, read_yaml
from .controllers import DEFAULT_KI
from .scenarios import SCENARIOS


@dataclass(frozen=True)
class EvalConfig:
    """What ``aerial-print evaluate`` runs: every controller on every scenario over the same seeds.

    ``env_kwargs`` go to ``gym.make(env_id, ...)`` for every controller (for example
    ``{"overrides": {"env": {"start": "segment", "max_episode_s": 20}}}``); the scenario adds its
    config file and the integral controller its ``flight.ki``.
    """

    env_id: str = "AerialPrint-v0"
    scenarios: tuple[str, ...] = SCENARIOS
    seeds: tuple[int, ...] = bounded(tuple(range(1000, 1010)), lo=0)
    ki: float = bounded(DEFAULT_KI, lo=0.0, lo_open=True, doc="integral gain of the se3_integral controller")
    env_kwargs: dict = dataclasses.field(default_factory=dict)
    workers: int = bounded(1, lo=1, hi=256, doc="episodes run in parallel processes")

    def __post_init__(self) -> None:
        if not self.scenarios:
            raise ConfigError("config key 'scenarios' must name at least one scenario, got []")
        if not self.seeds:
            raise ConfigError("config key 'seeds' must hold at least one seed, got []")
        if len(set(self.seeds)) != len(self.seeds):
            raise ConfigError(f"config key 'seeds' must not repeat a seed, got {list(self.seeds)}")
        if not isinstance(self.env_kwargs, Mapping):
            raise ConfigError(f"config key 'env_kwargs' must be a mapping, got {self.env_kwargs!r}")


def load_eval_config(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> EvalConfig:
    """Read an evaluation YAML (defaults when ``path`` is None) with optional nested overrides."""
    data: dict[str, Any] = read_yaml(path) if path is not None else {}
    if overrides:
        data = merge(data, overrides)
    return from_mapping(EvalConfig, data)
