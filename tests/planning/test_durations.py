"""Print times from toolpaths or estimated from material; pad-to-chunk transits."""

from __future__ import annotations

import numpy as np
import pytest

from aerial_print_env.config import FleetConfig, FlightConfig, SlicerConfig
from aerial_print_env.planning.durations import (
    approach_point, estimate_print_time, print_time_flown, print_time_from_toolpath, transit_times,
)
from aerial_print_env.slicing.toolpath import Toolpath

from .conftest import box


def _toolpath(start, end, feed) -> Toolpath:
    n = len(start)
    return Toolpath(np.array(start, float), np.array(end, float), np.full(n, 1e-7), np.array(feed, float),
                    np.zeros(n, int), np.ones(n, np.int8), np.tile([0.0, 0.0, 1.0], (n, 1)))


def test_toolpath_time_is_length_over_feed() -> None:
    tp = _toolpath([[0, 0, 0], [1, 0, 0], [1, 0, 0]], [[1, 0, 0], [1, 2, 0], [1, 0, 0]], [0.1, 0.5, 0.0])
    assert print_time_from_toolpath(tp) == pytest.approx(10.0 + 4.0)  # the zero-length move costs nothing


def test_toolpath_moving_without_feed_is_an_error() -> None:
    tp = _toolpath([[0, 0, 0]], [[1, 0, 0]], [0.0])
    with pytest.raises(ValueError, match="segment 0 moves 1 m with feed 0.0"):
        print_time_from_toolpath(tp)


def test_estimate_from_bead_section_and_speed() -> None:
    cfg = SlicerConfig(bead_width=0.01, layer_height=0.005, print_speed=0.1)
    assert estimate_print_time(1e-3, cfg) == pytest.approx(1e-3 / (0.01 * 0.005 * 0.1))
    with pytest.raises(ValueError, match="finite volume"):
        estimate_print_time(-1.0, cfg)


def test_transits_from_pads() -> None:
    p = approach_point(box((-0.5, -0.5, 0), (0.5, 0.5, 1.7)), approach_height=0.3)
    assert p == pytest.approx([0.0, 0.0, 2.0])
    t = transit_times(p[None], np.array([[1.5, 0, 0], [0, 0, 0]]), speed=0.5)
    assert t.shape == (1, 2)
    assert t[0] == pytest.approx([2.5 / 0.5, 2.0 / 0.5])
    with pytest.raises(ValueError, match="transit speed"):
        transit_times(p[None], np.zeros((1, 3)), 0.0)


def test_flown_print_time_counts_the_accelerations() -> None:
    """A 1 m line at 0.1 m/s: 10 s by the G-code, longer flown (the nozzle accelerates from rest and stops)."""
    line = Toolpath(np.zeros((1, 3)), np.array([[1.0, 0, 0]]), np.array([1e-6]), np.array([0.1]),
                    np.zeros(1, int), np.ones(1, np.int8), np.array([[0.0, 0, 1]]))
    gcode = print_time_from_toolpath(line)
    flown = print_time_flown(line, FleetConfig(), FlightConfig())
    assert gcode == pytest.approx(10.0)
    assert gcode < flown < 2 * gcode
