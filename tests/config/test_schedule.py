"""The schedule section of the config, and configs/shelter.yaml."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from aerial_print_env.config import ConfigError, ScheduleConfig, load_config
from aerial_print_env.geometry import builtin_mesh
from aerial_print_env.geometry.separation import separation

SHELTER = Path(__file__).resolve().parents[2] / "configs" / "shelter.yaml"


def test_defaults_and_overrides() -> None:
    assert load_config().schedule == ScheduleConfig()
    cfg = load_config(overrides={"schedule": {"mode": "sequential", "transit_speed": 1.5}})
    assert cfg.schedule.mode == "sequential" and cfg.schedule.transit_speed == 1.5


@pytest.mark.parametrize("key, value, message", [
    ("mode", "greedy", "config key 'schedule.mode' must be one of ['parallel', 'sequential'], got 'greedy'"),
    ("transit_speed", 0.0, "config key 'schedule.transit_speed' must be > 0.0, got 0.0"),
    ("max_body_tilt_deg", 60.0, "config key 'schedule.max_body_tilt_deg' must be <= 45.0, got 60.0"),
    ("speed", 1.0, "unknown config key 'schedule.speed'"),
])
def test_bad_values_are_named(key: str, value: object, message: str) -> None:
    with pytest.raises(ConfigError) as err:
        load_config(overrides={"schedule": {key: value}})
    assert message in str(err.value)


def test_shelter_fleet_can_lift_its_tanks_and_keep_its_pads_apart() -> None:
    cfg = load_config(SHELTER)
    fleet = cfg.fleet
    assert cfg.mesh == "shelter" and fleet.count * fleet.capacity_l[0] >= builtin_mesh("shelter").volume * 1e3
    full = fleet.uav.mass + fleet.uav.tank_mass + fleet.arm.mass + fleet.capacity_l[0]  # kg, 1 kg per litre
    assert 4 * fleet.uav.max_rotor_thrust / (full * 9.81) >= 1.95
    assert fleet.uav.rotor_arm * math.sqrt(2) >= 2 * fleet.uav.rotor_radius  # adjacent discs clear
    sep = separation(fleet, math.radians(45), cfg.schedule.max_body_tilt_deg)
    assert sep.distance == pytest.approx(1.605, abs=1e-3)
    # the rotors hang above the nozzle by more than they reach around it, so a chunk resting on a
    # 45-degree cut clears its neighbour's high side, and the print order keeps rotors off finished chunks
    clearance = fleet.arm.length_to_joint + fleet.arm.length_to_nozzle - fleet.uav.rotor_radius
    assert clearance >= fleet.uav.size * math.tan(math.radians(45))
    assert cfg.schedule.rotor_clearance == "order" and cfg.schedule.print_time == "flown"
    assert cfg.search.weight_concurrency > 0.0  # the schedule-aware chunker term is on for the shelter
    pad_gap = 2 * fleet.pad_radius * math.sin(math.pi / fleet.count)
    assert pad_gap >= 2 * fleet.uav.size + fleet.safety_margin
