"""The slicer section of the config: defaults, YAML keys, and bad values named with the key."""

from __future__ import annotations

from dataclasses import replace

import pytest

from aerial_print_env.config import ConfigError, SlicerConfig, load_config


def test_defaults_suit_the_dome() -> None:
    cfg = load_config().slicer
    assert cfg == SlicerConfig()
    assert (cfg.layer_height, cfg.bead_width, cfg.walls, cfg.infill_density) == (0.006, 0.010, 2, 1.0)
    assert cfg.mode == "planar" and cfg.backend == "builtin" and cfg.wall_order == "outer-first"


def test_yaml_overrides() -> None:
    cfg = load_config(overrides={"slicer": {"mode": "base-parallel", "infill_pattern": "grid", "walls": 0}}).slicer
    assert cfg.mode == "base-parallel" and cfg.infill_pattern == "grid" and cfg.walls == 0


@pytest.mark.parametrize("key, value, message", [
    ("bead_width", 0.0, "slicer.bead_width' must be > 0"),
    ("infill_density", 1.5, "slicer.infill_density' must be <= 1"),
    ("mode", "spiral", "slicer.mode' must be one of"),
    ("wall_order", "random", "slicer.wall_order"),
    ("walls", 2.5, "slicer.walls' must be an integer"),
])
def test_bad_values_name_the_key(key: str, value: object, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_config(overrides={"slicer": {key: value}})


def test_construction_is_checked_too() -> None:
    with pytest.raises(ConfigError, match="slicer.layer_height"):
        SlicerConfig(layer_height=-0.001)
    with pytest.raises(ConfigError, match="slicer.travel_speed"):
        replace(SlicerConfig(), travel_speed=0.0)
