"""Infill: hatch lines fill the area at the density's spacing, stay inside it, and are ordered to travel little."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.slicing.infill import hatch, infill_lines, order_infill, order_segments, travel_length


def _total(seg: np.ndarray) -> float:
    return float(np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1).sum())


@settings(max_examples=40, deadline=None)
@given(angle=st.floats(0.0, math.pi), spacing=st.floats(0.004, 0.02),
       w=st.floats(0.1, 0.4), h=st.floats(0.1, 0.4))
def test_hatch_length_times_spacing_is_the_area(angle: float, spacing: float, w: float, h: float) -> None:
    area = shapely.box(0.0, 0.0, w, h)
    seg = hatch(area, spacing, angle)
    # each scanline is off by at most its own share at the two ends: bounded by one spacing of the perimeter
    assert abs(_total(seg) * spacing - area.area) <= spacing * (w + h) * 1.01
    inside = shapely.contains_xy(area.buffer(1e-9), seg.reshape(-1, 2)[:, 0], seg.reshape(-1, 2)[:, 1])
    assert inside.all()


def test_hatch_lines_are_parallel_and_spaced() -> None:
    seg = hatch(shapely.box(0, 0, 1, 1), 0.1, 0.0)
    assert len(seg) == 10
    assert np.allclose(seg[:, 0, 1], seg[:, 1, 1])
    assert np.allclose(np.sort(seg[:, 0, 1]), 0.05 + 0.1 * np.arange(10))
    assert _total(seg) == pytest.approx(10.0)


def test_hatch_skips_holes() -> None:
    ring = shapely.box(0, 0, 1, 1).difference(shapely.box(0.3, 0.3, 0.7, 0.7))
    seg = hatch(ring, 0.01, 0.3)
    assert _total(seg) * 0.01 == pytest.approx(ring.area, rel=0.01)
    mids = seg.mean(axis=1)
    assert not shapely.contains_xy(shapely.box(0.3, 0.3, 0.7, 0.7), mids[:, 0], mids[:, 1]).any()


def test_empty_area_gives_no_lines() -> None:
    assert hatch(shapely.Polygon(), 0.01, 0.0).shape == (0, 2, 2)
    assert infill_lines(shapely.box(0, 0, 1, 1), 0.01, 0.0, "lines", 0.0, 0).shape == (0, 2, 2)


def test_lines_alternate_direction_per_layer_and_grid_crosses() -> None:
    area = shapely.box(0, 0, 0.2, 0.2)
    even = infill_lines(area, 0.01, 1.0, "lines", 0.0, 0)
    odd = infill_lines(area, 0.01, 1.0, "lines", 0.0, 1)
    assert np.allclose(even[:, 0, 1], even[:, 1, 1]) and np.allclose(odd[:, 0, 0], odd[:, 1, 0])
    grid = infill_lines(area, 0.01, 0.5, "grid", 0.0, 0)
    assert _total(grid) == pytest.approx(_total(infill_lines(area, 0.01, 0.5, "lines", 0.0, 0)), rel=1e-9)
    with pytest.raises(ValueError, match="pattern"):
        infill_lines(area, 0.01, 1.0, "honeycomb", 0.0, 0)


def test_order_segments_keeps_every_segment_and_shortens_travel() -> None:
    rng = np.random.default_rng(0)
    seg = hatch(shapely.box(0, 0, 0.5, 0.5), 0.01, 0.4)
    shuffled = seg[rng.permutation(len(seg))]
    out = order_segments(shuffled, np.zeros(2))
    key = lambda s: np.round(np.sort(s.reshape(len(s), 4), axis=1), 12)  # noqa: E731
    assert len(out) == len(seg)
    assert sorted(map(tuple, key(out))) == sorted(map(tuple, key(shuffled)))

    def travel(s: np.ndarray) -> float:
        return float(np.linalg.norm(s[1:, 0] - s[:-1, 1], axis=1).sum())

    assert travel(out) < 0.2 * travel(shuffled)


@pytest.mark.parametrize("x0", [0.0, 0.3, 0.5, 1.0])
def test_order_infill_is_never_worse_than_greedy(x0: float) -> None:
    band = shapely.box(0, 0, 1.0, 0.05).union(shapely.box(0.95, 0, 1.0, 0.6))  # an L-shaped band
    seg = hatch(band, 0.01, math.radians(60))
    start = np.array([x0, -0.01])
    greedy, best = order_segments(seg, start), order_infill(seg, start)
    assert len(best) == len(seg)
    assert travel_length(best, start) <= travel_length(greedy, start) + 1e-12
    forced = order_segments(seg, start, first=3)
    assert np.allclose(np.sort(forced[0].ravel()), np.sort(seg[3].ravel()))


def test_small_and_large_orderings_agree() -> None:
    from aerial_print_env.slicing import infill

    rng = np.random.default_rng(3)
    seg = rng.random((40, 2, 2))
    small = order_segments(seg, np.zeros(2), first=5)
    old, infill._SMALL = infill._SMALL, 0
    try:
        large = order_segments(seg, np.zeros(2), first=5)
    finally:
        infill._SMALL = old
    assert np.array_equal(small, large)
