"""The flight section of the config: defaults, bounds and unknown keys."""

import pytest

from aerial_print_env.config import ConfigError, FlightConfig, load_config


def test_defaults_are_consistent():
    cfg = FlightConfig()
    assert cfg.physics_rate_hz >= 500 and cfg.physics_rate_hz % cfg.controller_rate_hz == 0
    assert cfg.print_acceleration <= cfg.max_acceleration


def test_out_of_range_and_unknown_keys_name_the_key():
    with pytest.raises(ConfigError, match="flight.kR"):
        load_config(overrides={"flight": {"kR": -1.0}})
    with pytest.raises(ConfigError, match="flight.gain"):
        load_config(overrides={"flight": {"gain": 1.0}})
    assert load_config(overrides={"flight": {"ki": 2.0}}).flight.ki == 2.0
