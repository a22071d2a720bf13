"""Walls: loops half a bead inside the contour, a bead apart, holes included, infill area left inside."""

from __future__ import annotations

import pytest
import shapely

from aerial_print_env.slicing.toolpath import MoveType
from aerial_print_env.slicing.walls import Island, islands, polygons

W = 0.01


def _length(ring) -> float:
    return shapely.LineString(ring).length


def test_box_walls_are_offset_rectangles() -> None:
    (isl,) = islands(shapely.box(0, 0, 0.2, 0.15), W, 3)
    assert len(isl.walls) == 3
    for depth, rings in enumerate(isl.walls):
        (ring,) = rings
        d = (depth + 0.5) * W
        assert _length(ring) == pytest.approx(2 * (0.2 - 2 * d) + 2 * (0.15 - 2 * d), rel=1e-12)
        assert ring[0] == pytest.approx(ring[-1])
    assert isl.infill_area.area == pytest.approx((0.2 - 6 * W) * (0.15 - 6 * W))
    assert Island.kind(0) == MoveType.WALL_OUTER and Island.kind(2) == MoveType.WALL_INNER


def test_hole_gets_its_own_loops() -> None:
    square = shapely.box(0, 0, 0.2, 0.2).difference(shapely.box(0.08, 0.08, 0.12, 0.12))
    (isl,) = islands(square, W, 2)
    assert [len(r) for r in isl.walls] == [2, 2]
    hole_loop = min(isl.walls[0], key=_length)
    assert _length(hole_loop) == pytest.approx(4 * (0.04 + W))


def test_two_islands_and_a_too_thin_one() -> None:
    region = shapely.MultiPolygon([shapely.box(0, 0, 0.1, 0.1), shapely.box(0.3, 0, 0.4, 0.1),
                                   shapely.box(0.6, 0, 0.605, 0.1)])
    out = islands(region, W, 2)
    assert len(out) == 3
    assert [len(i.walls) for i in out] == [2, 2, 0]


def test_walls_stop_when_the_part_is_used_up() -> None:
    (isl,) = islands(shapely.box(0, 0, 0.2, 0.035), W, 5)
    assert len(isl.walls) == 2  # centrelines at 5 and 15 mm inside fit, at 25 mm nothing is left
    assert isl.infill_area.is_empty


def test_polygons_flattens_collections() -> None:
    geom = shapely.GeometryCollection([shapely.box(0, 0, 1, 1), shapely.LineString([(0, 0), (1, 1)])])
    assert len(polygons(geom)) == 1
    assert polygons(shapely.Polygon()) == []
