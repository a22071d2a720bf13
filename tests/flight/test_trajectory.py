"""Toolpath -> nozzle reference: smooth through corners, on the path, timed, extruding right."""

import numpy as np
import pytest

from aerial_print_env.config import FleetConfig, FlightConfig
from aerial_print_env.flight.shapes import circle, ring_layer, square
from aerial_print_env.flight.trajectory import TAKEOFF_CLEARANCE, nozzle_reference
from aerial_print_env.slicing.toolpath import Toolpath

FLEET = FleetConfig(count=1)
FLIGHT = FlightConfig()


@pytest.fixture(scope="module")
def square_ref():
    return nozzle_reference(square(0.2, 0.05, (0.5, 0.0)), FLEET, FLIGHT, pad=(0.0, 0.0, 0.0))


def test_starts_and_ends_at_rest_above_the_pad(square_ref):
    r = square_ref
    for i in (0, -1):
        np.testing.assert_allclose(r.position[i], [0, 0, TAKEOFF_CLEARANCE], atol=1e-9)
        assert np.linalg.norm(r.velocity[i]) < 1e-9
    assert np.all(np.diff(r.t) > 0)


def test_velocity_continuous_and_acceleration_bounded_through_corners(square_ref):
    r = square_ref
    dv = np.linalg.norm(np.diff(r.velocity, axis=0), axis=1)
    assert dv.max() < FLIGHT.max_acceleration * r.dt * 1.5  # no velocity jump anywhere
    ext = r.extruding
    a_ext = np.linalg.norm(r.acceleration[ext], axis=1)
    assert np.percentile(a_ext, 99) <= 2.0 * FLIGHT.print_acceleration
    assert a_ext.max() <= FLIGHT.max_acceleration
    assert np.all(np.isfinite(r.snap)) and np.abs(r.snap).max() < 1e3


def test_reference_stays_on_the_polyline(square_ref):
    assert 0.0 < square_ref.max_deviation <= FLIGHT.junction_deviation * 1.05


def test_print_speed_is_met_on_straight_runs():
    r = nozzle_reference(square(0.4, 0.05), FLEET, FLIGHT, speed=0.1)
    speed = np.linalg.norm(r.velocity[r.extruding], axis=1)
    assert speed.max() == pytest.approx(0.1, rel=1e-3)
    assert np.median(speed) == pytest.approx(0.1, rel=0.05)


def test_travel_is_not_extruding_and_flow_integrates_to_the_volume():
    tp = ring_layer(0.3, 0.03, 0.006, (1.0, 0.0))
    r = nozzle_reference(tp, FLEET, FLIGHT, pad=(1.0, 0.0, 0.0))
    travel = r.segment >= 0
    travel &= tp.kind[np.clip(r.segment, 0, None)] == 0
    assert not r.extruding[travel].any()
    assert not r.extruding[r.segment < 0].any()
    assert np.sum(r.flow) * r.dt == pytest.approx(tp.total_volume, rel=0.02)


def test_sample_is_vectorised_and_matches_the_grid(square_ref):
    r = square_ref
    s = r.sample(r.t[100:110])
    np.testing.assert_allclose(s.position, r.position[100:110], atol=1e-12)
    mid = r.sample((r.t[200] + r.t[201]) / 2)
    np.testing.assert_allclose(mid.position[0], (r.position[200] + r.position[201]) / 2)
    with pytest.raises(ValueError, match="non-finite"):
        r.sample(np.array([np.nan]))


def test_gentle_circle_tracks_the_chords_closely():
    r = nozzle_reference(circle(0.2, 0.05, segments=72), FLEET, FLIGHT)
    assert r.max_deviation < 1e-3


def test_bad_inputs_are_refused():
    with pytest.raises(ValueError, match="empty"):
        nozzle_reference(Toolpath.empty(), FLEET, FLIGHT)
    with pytest.raises(ValueError, match="speed"):
        nozzle_reference(square(), FLEET, FLIGHT, speed=-1.0)
