"""The separation rule: the formula from airframe and arm, footprints and conflicting pairs."""

from __future__ import annotations

import math

import pytest

from aerial_print_env.config import ArmConfig, FleetConfig
from aerial_print_env.geometry.separation import (
    arm_reach, conflict_pairs, footprint, footprint_distances, separation,
)

from ..planning.conftest import box


def test_distance_formula_rigid_arm() -> None:
    fleet = FleetConfig()
    sep = separation(fleet, phi_max=math.radians(40), max_body_tilt_deg=10.0)
    beta = math.radians(10)
    r = 0.25 * math.sin(beta) + 0.20 * math.sin(beta)  # rigid arm held vertical: phi_max plays no part
    assert sep.half_span == pytest.approx(0.30 + 0.19)
    assert sep.arm_reach == pytest.approx(r)
    assert sep.distance == pytest.approx(2 * (0.49 + r) + 0.2)


def test_actuated_arm_reaches_to_phi_max() -> None:
    fleet = FleetConfig(arm=ArmConfig(mode="actuated", tilt=0.1))
    r = arm_reach(fleet, phi_max=math.radians(40), max_body_tilt_deg=5.0)
    b = math.radians(5)
    assert r == pytest.approx(0.25 * math.sin(b) + 0.20 * math.sin(math.radians(40) + b))


def test_bigger_airframe_or_margin_widens_the_separation() -> None:
    base = separation(FleetConfig(), 0.5, 10.0).distance
    assert separation(FleetConfig(safety_margin=1.0), 0.5, 10.0).distance == pytest.approx(base + 0.8)
    from aerial_print_env.config import UAVConfig

    assert separation(FleetConfig(uav=UAVConfig(rotor_arm=0.5)), 0.5, 10.0).distance == pytest.approx(base + 0.4)


def test_footprint_distance_and_conflicts() -> None:
    a = box((0, 0, 0), (1, 1, 1))
    b = box((1.5, 0, 2), (2, 1, 3))  # 0.5 m to the side, higher up: horizontal distance counts
    c = box((0, 4, 0), (1, 5, 1))
    fps = [footprint(m) for m in (a, b, c)]
    assert fps[0].area == pytest.approx(1.0)
    d = footprint_distances(fps)
    assert d[0, 1] == pytest.approx(0.5)
    assert d[0, 2] == pytest.approx(3.0)
    assert conflict_pairs(d, 1.0) == ((0, 1),)
    assert conflict_pairs(d, 0.5) == ()  # at exactly D apart the pair may print at once
