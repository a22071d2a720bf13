"""Single-UAV runs in MuJoCo: tracking accuracy, the swinging arm, the emptying tank, failures."""

from dataclasses import replace

import numpy as np
import pytest

from aerial_print_env.config import FleetConfig, FlightConfig
from aerial_print_env.sim.runner import fly_toolpath, simulate
from aerial_print_env.flight.shapes import circle, square
from aerial_print_env.flight.trajectory import body_reference_from, nozzle_reference

FLEET = FleetConfig(count=1)


@pytest.fixture(scope="module")
def circle_run():
    return fly_toolpath(circle(0.2, 0.05, (1.5, 0.0)), FLEET, FlightConfig(), arm_mode="rigid",
                        speed=0.1, pad=(1.5, 0.0, 0.0))


def test_rigid_arm_tracks_within_3mm_rms(circle_run):
    r = circle_run
    assert r.failure == ""
    assert r.rms_mm <= 3.0 and r.p95_mm >= r.rms_mm * 0.5 and r.max_mm >= r.p95_mm
    assert r.extruding.any() and r.sim_seconds > 10
    assert set(r.summary()) >= {"rms_mm", "p95_mm", "max_mm", "sim_seconds", "wall_seconds", "realtime_factor"}


def test_tank_mass_falls_by_the_extruded_volume(circle_run):
    tp = circle(0.2, 0.05, (1.5, 0.0))
    rho = FLEET.extruder.density
    assert circle_run.material_used_m3 == pytest.approx(tp.total_volume, rel=0.02)
    assert circle_run.tank_mass_start - circle_run.tank_mass_end == pytest.approx(tp.total_volume * rho, rel=0.02)


def test_stable_with_a_passive_arm_swinging():
    flight = FlightConfig()
    nozzle = nozzle_reference(square(0.2, 0.05, (0.5, 0.0)), FLEET, flight, speed=0.1)
    body = body_reference_from(nozzle, FLEET, flight)
    r = simulate(body, FLEET, flight, arm_mode="passive", nozzle_ref=nozzle, arm_angle0=0.35)
    assert r.failure == ""
    early = r.t < 2.0
    assert np.ptp(r.arm_angle[early]) > 0.3  # it really swings
    assert np.abs(r.arm_angle[r.t > 0.7 * r.t[-1]]).max() < 0.05  # and the swing dies out
    assert r.rms_mm < 10.0 and np.abs(r.body - body.sample(r.t).position).max() < 0.05


def test_nan_in_the_reference_is_reported_not_flown():
    flight = FlightConfig()
    nozzle = nozzle_reference(square(0.2, 0.05), FLEET, flight)
    body = body_reference_from(nozzle, FLEET, flight)
    pos = body.position.copy()
    pos[len(pos) // 2: len(pos) // 2 + 10] = np.nan
    r = simulate(replace(body, position=pos), FLEET, flight, nozzle_ref=nozzle)
    assert "non-finite controller input" in r.failure and "ref.position" in r.failure
    assert np.all(np.isfinite(r.measured))
    assert r.sim_seconds < nozzle.duration


def test_actuated_arm_follows_the_tool_axis_and_the_nozzle_stays_on_track():
    """Planar G-code (+z): the arm turns from its rest tilt to the vertical axis, prints, turns back."""
    from aerial_print_env.config import ArmConfig

    fleet = FleetConfig(count=1, arm=ArmConfig(mode="actuated", tilt=0.3))
    r = fly_toolpath(square(0.15, 0.05, (0.5, 0.0)), fleet, FlightConfig(), speed=0.1)
    assert r.failure == "" and r.arm_mode == "actuated"
    assert abs(r.arm_angle[0] - 0.3) < 1e-9 and abs(r.arm_angle[-1] - 0.3) < 0.02
    assert np.abs(r.arm_angle[r.extruding]).max() < 0.05  # the lean's compensation only
    assert r.rms_mm < 3.0 and r.axis_rms_deg < 1.0


def test_actuated_arm_flies_a_tilted_tool_axis():
    from aerial_print_env.config import ArmConfig

    tp = square(0.15, 0.05, (0.5, 0.0))
    axis = np.array([-1.0, 0.0, 1.0]) / np.sqrt(2.0)
    tp = replace(tp, tool_axis=np.tile(axis, (len(tp), 1)))
    r = fly_toolpath(tp, FleetConfig(count=1, arm=ArmConfig(mode="rigid")), FlightConfig(), arm_mode="actuated",
                     speed=0.1)
    assert r.failure == "" and r.arm_mode == "actuated"
    assert r.rms_mm < 3.0 and r.axis_rms_deg < 1.0 and r.axis_max_deg < 3.0
    assert abs(np.median(np.abs(r.arm_angle[r.extruding])) - np.pi / 4) < 0.05
    rigid = fly_toolpath(tp, FLEET, FlightConfig(), arm_mode="rigid", speed=0.1)
    assert rigid.axis_rms_deg > 40.0  # a rigid arm cannot follow it
