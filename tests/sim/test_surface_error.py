"""The surface error of printed beads (:mod:`aerial_print_env.sim.surface_error`): a flat wall printed
exactly scores 0, planar layers on a sloped wall leave the expected cusp, layers along the slope do not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aerial_print_env.sim.surface_error import bead_segments, inside_solid, surface_deviation

W, H = 0.010, 0.006  # bead width and layer height, m
SPACING = 0.5 * W


def _wall(theta: float, layers: int = 10, lines: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Beads of a wall whose material fills x <= z tan(theta) (outward normal (cos, 0, -sin)), printed
    in horizontal layers: nozzle on each layer's top, the outer line half a bead width inside the
    section at mid-layer; lines along y. Centres in print order and the line of each bead."""
    y = np.arange(-0.1, 0.1 + 1e-12, SPACING)
    centres, group = [], []
    for k in range(layers):
        x_c = (k + 0.5) * H * math.tan(theta)
        for j in range(lines):
            x = x_c - (j + 0.5) * W
            centres.append(np.column_stack([np.full_like(y, x), y, np.full_like(y, (k + 1) * H)]))
            group.append(np.full(len(y), k * lines + j))
    return np.concatenate(centres), np.concatenate(group)


def _surface(theta: float, z0: float, z1: float, count: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """Points evenly spread on the wall's plane between heights z0 and z1, |y| <= 5 cm, and its normal."""
    rng = np.random.default_rng(0)
    z = rng.uniform(z0, z1, count)
    y = rng.uniform(-0.05, 0.05, count)
    pts = np.column_stack([z * math.tan(theta), y, z])
    return pts, np.tile([math.cos(theta), 0.0, -math.sin(theta)], (count, 1))


def _deviation(theta: float, rotate: float = 0.0) -> np.ndarray:
    """The wall at ``theta`` printed in horizontal layers, then everything turned by ``rotate`` about y."""
    c, g = _wall(theta)
    pts, nrm = _surface(theta, 2 * H, 8 * H)
    axis = np.tile([0.0, 0.0, 1.0], (len(c), 1))
    r = np.array([[math.cos(rotate), 0.0, math.sin(rotate)], [0.0, 1.0, 0.0],
                  [-math.sin(rotate), 0.0, math.cos(rotate)]])
    a, b, d = bead_segments(c @ r.T, axis @ r.T, g, max_gap=1.5 * SPACING)
    return surface_deviation(pts @ r.T, nrm @ r.T, a, b, d, W, H)


def test_flat_wall_printed_exactly_scores_zero() -> None:
    dev = _deviation(0.0)
    assert np.max(np.abs(dev)) < 1e-5


@pytest.mark.parametrize("deg", [20.0, 45.0])
def test_planar_layers_on_a_slope_leave_the_cusp(deg: float) -> None:
    theta = math.radians(deg)
    dev = _deviation(theta)
    cusp = 0.5 * H * math.sin(theta)  # the stair straddles the surface: +- h/2 |n . d|
    assert np.max(np.abs(dev)) == pytest.approx(cusp, rel=0.02)
    assert np.percentile(np.abs(dev), 95) > 0.8 * cusp
    assert (dev > 0).mean() == pytest.approx(0.5, abs=0.1)  # as much excess as gap


def test_layers_along_the_slope_leave_no_cusp() -> None:
    """A 45 deg wall printed with the tool axis along it (the vertical wall turned) scores 0 again."""
    dev = _deviation(0.0, rotate=math.radians(45.0))
    assert np.max(np.abs(dev)) < 1e-5


def test_missing_material_is_a_gap_capped_at_reach() -> None:
    c, g = _wall(0.0)
    pts, nrm = _surface(0.0, 2 * H, 8 * H, 50)
    a, b, d = bead_segments(c, np.tile([0.0, 0.0, 1.0], (len(c), 1)), g, max_gap=1.5 * SPACING)
    dev = surface_deviation(pts + [0.004, 0.0, 0.0], nrm, a, b, d, W, H)  # surface 4 mm outside the wall
    assert dev == pytest.approx(np.full(50, -0.004), abs=1e-5)
    far = surface_deviation(pts + [0.1, 0.0, 0.0], nrm, a, b, d, W, H)
    assert far == pytest.approx(np.full(50, -1.5 * W))


def test_bead_segments_break_at_gaps_and_groups() -> None:
    c = np.array([[0, 0, 0], [0.005, 0, 0], [0.1, 0, 0], [0.105, 0, 0], [0.11, 0, 0]], float)
    a, b, d = bead_segments(c, np.tile([0, 0, 2.0], (5, 1)), np.array([0, 0, 0, 0, 1]), max_gap=0.01)
    assert len(a) == 3  # 0-1, 2-3 joined; 4 alone (another group)
    assert np.allclose(d, [0, 0, 1])
    assert inside_solid(np.array([[0.0025, 0.004, -0.003], [0.0025, 0.006, -0.003], [0.05, 0, -0.003]]),
                        a, b, d, W, H).tolist() == [True, False, False]


def test_edge_distance_on_a_box() -> None:
    import trimesh

    from aerial_print_env.sim.surface_error import edge_distance

    box = trimesh.creation.box((1.0, 1.0, 1.0))
    d = edge_distance(box, np.array([[0.5, 0.0, 0.0], [0.5, 0.4, 0.0], [0.5, 0.5, 0.5]]))
    assert d == pytest.approx([0.5, 0.1, 0.0], abs=6e-4)
