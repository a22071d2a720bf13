"""Named starting points of the fleet environment: which structure, fleet and schedule it prints.

``parallel_env(preset="concurrent")`` prints the ring (``configs/ring.yaml``), where four UAVs
print at once for the whole print; ``preset="paper"`` (the default) the paper's dome, where one
prints at a time. A preset only picks the base config: every other keyword (``scenario=``,
``fleet=``, ``overrides=``, ``control_mode=``, ...) still adjusts it. ``preset`` and ``config``
are exclusive (both name the base config).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..config import ConfigError

__all__ = ["PRESETS", "Preset", "apply_preset"]


@dataclass(frozen=True)
class Preset:
    """A named base config (a packaged config name, as ``load_config`` takes it) and what it is for."""

    config: str
    about: str


PRESETS: dict[str, Preset] = {
    "paper": Preset("dome", "the paper's 25.24 L dome, 8 UAVs x 4 L: one UAV prints at a time"),
    "concurrent": Preset("ring", "the 25.0 L ring with four gateways, 8 UAVs x 4 L: four UAVs print at once,"
                                 " in two waves"),
}


def apply_preset(kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` with a ``preset`` keyword replaced by the ``config`` it names (a copy)."""
    kwargs = dict(kwargs)
    if "preset" not in kwargs:
        return kwargs
    name = kwargs.pop("preset")
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}")
    if kwargs.get("config") is not None:
        raise ConfigError(f"give either preset={name!r} or config={kwargs['config']!r}, not both"
                          " (both name the base config)")
    kwargs["config"] = PRESETS[name].config
    return kwargs
