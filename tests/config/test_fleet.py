"""The airframe adds up: rotor thrust from the propeller, discs that fit, a load the rotors can lift."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.config import ConfigError, ExtruderConfig, FleetConfig, UAVConfig, load_config, save_config
from aerial_print_env.config.fleet import AIR_DENSITY_ISA, GRAVITY, MATERIAL_DENSITY


def test_default_airframe_passes_with_its_documented_figures():
    fleet = FleetConfig()
    u = fleet.uav
    assert u.max_rotor_thrust == pytest.approx(43.9, abs=0.05)
    assert sum(fleet.full_mass(4e-3).values()) == pytest.approx(7.1)
    assert fleet.thrust_to_weight == pytest.approx(2.52, abs=0.01)
    assert fleet.thrust_to_weight >= fleet.min_thrust_to_weight == 1.5
    assert u.tip_mach == pytest.approx(0.44, abs=0.005)
    assert u.size == pytest.approx(0.49)


@settings(max_examples=40, deadline=None)
@given(ct=st.floats(0.05, 0.15), rpm=st.floats(2000.0, 9000.0), r=st.floats(0.05, 0.2))
def test_rotor_thrust_is_ct_rho_n2_d4(ct, rpm, r):
    u = UAVConfig(thrust_coefficient=ct, max_rotor_rpm=rpm, rotor_radius=r)
    n, d = rpm / 60.0, 2.0 * r
    assert u.max_rotor_thrust == pytest.approx(ct * AIR_DENSITY_ISA * n * n * d ** 4, rel=1e-12)
    # twice the speed, four times the thrust; 2^(1/4) the diameter, twice the thrust
    assert UAVConfig(thrust_coefficient=ct, max_rotor_rpm=rpm / 2, rotor_radius=r).max_rotor_thrust \
        == pytest.approx(u.max_rotor_thrust / 4)


def test_the_old_airframe_could_not_give_35_n():
    """The 12-inch (r = 0.15 m) propeller of the old default gives about 20 N at ~8,500 rpm, not 35 N."""
    old = UAVConfig(rotor_radius=0.15, max_rotor_rpm=8500.0)
    assert 20.0 <= old.max_rotor_thrust <= 25.0


def test_overlapping_rotor_discs_are_refused():
    with pytest.raises(ConfigError, match=r"rotor_radius.*overlap.*at most 0\.212 m"):
        UAVConfig(rotor_arm=0.30, rotor_radius=0.22)
    UAVConfig(rotor_arm=0.30, rotor_radius=0.21)  # 0.004 m apart: fits
    with pytest.raises(ConfigError, match="rotor_radius"):
        load_config(overrides={"fleet": {"uav": {"rotor_radius": 0.25}}})


def test_supersonic_tips_are_refused():
    with pytest.raises(ConfigError, match=r"max_rotor_rpm.*Mach 0\.8"):
        UAVConfig(max_rotor_rpm=13700.0)


def test_weak_airframe_is_refused_naming_the_figures():
    with pytest.raises(ConfigError) as info:
        load_config(overrides={"fleet": {"capacity_l": [10.0]}})
    msg = str(info.value)
    # the ratio and the minimum, the thrust, the mass breakdown, and what to change
    for part in ("fleet.min_thrust_to_weight", "1.37 < 1.5", "4 x 43.9 N = 175.6 N", "13.10 kg", "body 2.5",
                 "tank 0.3", "material 10.00", "arm 0.3", "at most 8.83 L", "rotor_radius"):
        assert part in msg, (part, msg)
    assert 4 * FleetConfig().uav.max_rotor_thrust / (13.1 * GRAVITY) == pytest.approx(1.366, abs=1e-3)


def test_cementitious_four_litres_and_a_smaller_airframe():
    cement = ExtruderConfig(material="cementitious")
    fleet = FleetConfig(extruder=cement)  # 8 kg of mortar: T/W 1.61 with the default airframe
    assert fleet.thrust_to_weight == pytest.approx(4 * 43.9 / (11.1 * GRAVITY), rel=1e-3)
    with pytest.raises(ConfigError, match=r"smaller tank \(fleet\.capacity_l at most 4\.42 L of cementitious\)"):
        FleetConfig(extruder=cement, capacity_l=(5.0,))
    with pytest.raises(ConfigError, match="bigger airframe"):
        FleetConfig(extruder=cement, uav=UAVConfig(rotor_radius=0.15))
    # the minimum is a config key
    FleetConfig(extruder=cement, capacity_l=(5.0,), min_thrust_to_weight=1.3)


def test_the_check_uses_the_most_loaded_uav():
    with pytest.raises(ConfigError, match="12 L"):
        FleetConfig(count=3, capacity_l=(2.0, 12.0, 4.0))


def test_density_presets():
    assert ExtruderConfig().density == 1000.0 and ExtruderConfig().material == "generic"
    for name, rho in MATERIAL_DENSITY.items():
        assert ExtruderConfig(material=name).density == rho
    assert MATERIAL_DENSITY["pu_foam"] < 100 < MATERIAL_DENSITY["clay"] < MATERIAL_DENSITY["cementitious"]
    assert ExtruderConfig(material="custom", material_density=1500.0).density == 1500.0
    with pytest.raises(ConfigError, match="material_density' is needed with material: custom"):
        ExtruderConfig(material="custom")
    with pytest.raises(ConfigError, match="only read with material: custom; material: clay is 1800"):
        load_config(overrides={"fleet": {"extruder": {"material": "clay", "material_density": 900.0}}})
    with pytest.raises(ConfigError, match="must be one of"):
        load_config(overrides={"fleet": {"extruder": {"material": "butter"}}})
    with pytest.raises(ConfigError, match="must be > 0"):
        load_config(overrides={"fleet": {"extruder": {"material": "custom", "material_density": 0.0}}})


def test_foam_lets_a_large_tank_fly_and_the_tank_mass_follows_density():
    foam = FleetConfig(capacity_l=(30.0,), extruder=ExtruderConfig(material="pu_foam"))
    assert foam.full_mass(30e-3)["material"] == pytest.approx(0.96)
    assert foam.thrust_to_weight > 4.0


def test_airframe_round_trips_through_yaml(tmp_path):
    cfg = load_config(overrides={"fleet": {"extruder": {"material": "custom", "material_density": 1200.0},
                                           "uav": {"rotor_radius": 0.2}}})
    again = load_config(save_config(cfg, tmp_path / "c.yaml"))
    assert again == cfg and again.fleet.extruder.density == 1200.0
    assert math.isclose(again.fleet.uav.max_rotor_thrust, cfg.fleet.uav.max_rotor_thrust)


def test_max_rotor_thrust_is_no_longer_a_key():
    with pytest.raises(ConfigError, match="unknown config key 'fleet.uav.max_rotor_thrust'"):
        load_config(overrides={"fleet": {"uav": {"max_rotor_thrust": 35.0}}})
