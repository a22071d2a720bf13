"""Bead deviation against the planned extrusion: exact distances, coverage, precision, material."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.sim.metrics import PathDistance, point_segment_distance, print_metrics
from aerial_print_env.slicing.toolpath import MoveType, Toolpath

W = 0.01


def toolpath(points: np.ndarray, extrude: np.ndarray | None = None) -> Toolpath:
    start, end = points[:-1], points[1:]
    n = len(start)
    extrude = np.ones(n, dtype=bool) if extrude is None else extrude
    length = np.linalg.norm(end - start, axis=1)
    return Toolpath(start, end, np.where(extrude, length * W * 0.006, 0.0), np.full(n, 0.1),
                    np.zeros(n, dtype=int), np.where(extrude, MoveType.WALL_OUTER, MoveType.TRAVEL).astype(np.int8),
                    np.tile([0.0, 0.0, 1.0], (n, 1)))


def square(side: float = 0.2) -> np.ndarray:
    return np.array([[0, 0, 0], [side, 0, 0], [side, side, 0], [0, side, 0], [0, 0, 0]], dtype=float)


def test_point_segment_distance() -> None:
    a = np.zeros((4, 3))
    b = np.tile([1.0, 0, 0], (4, 1))
    p = np.array([[0.5, 1, 0], [-1, 0, 0], [2, 0, 1], [0.3, 0, 0]])
    np.testing.assert_allclose(point_segment_distance(p, a, b), [1.0, 1.0, np.sqrt(2), 0.0])
    # a degenerate segment is a point
    assert point_segment_distance(p[:1], a[:1], a[:1])[0] == pytest.approx(np.hypot(0.5, 1))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 100_000))
def test_distance_matches_brute_force(seed: int) -> None:
    rng = np.random.default_rng(seed)
    pts = np.cumsum(rng.normal(scale=0.05, size=(12, 3)), axis=0)
    tp = toolpath(pts, rng.random(11) < 0.7 if seed % 2 else None)
    if not tp.extruding.any():
        return
    q = pts.mean(axis=0) + rng.normal(scale=0.1, size=(50, 3))
    ext = tp.select(tp.extruding)
    brute = np.min([point_segment_distance(q, np.broadcast_to(a, q.shape), np.broadcast_to(b, q.shape))
                    for a, b in zip(ext.start, ext.end)], axis=0)
    got = PathDistance(tp, W).distance(q)
    far = brute > 20 * W
    np.testing.assert_allclose(got[~far], brute[~far], atol=1e-12)
    assert np.all(np.abs(got[far] - brute[far]) <= W / 4 + 1e-12)


def test_travel_is_not_part_of_the_plan() -> None:
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], dtype=float)
    pd = PathDistance(toolpath(pts, np.array([True, False])), W)
    assert pd.planned_length == pytest.approx(1.0)
    assert pd.distance(np.array([[1.0, 1.0, 0.0]]))[0] == pytest.approx(1.0)


def test_plan_without_extrusion_is_refused() -> None:
    with pytest.raises(ValueError, match="no extrusion"):
        PathDistance(toolpath(square(), np.zeros(4, dtype=bool)), W)


def beads_along(pts: np.ndarray, spacing: float, offset: np.ndarray) -> np.ndarray:
    out = []
    for a, b in zip(pts[:-1], pts[1:]):
        n = int(np.ceil(np.linalg.norm(b - a) / spacing))
        out.append(a + np.linspace(0, 1, n, endpoint=False)[:, None] * (b - a))
    return np.concatenate(out) + offset


@pytest.mark.parametrize("dz, precision, coverage", [(0.0, 1.0, 1.0), (0.002, 1.0, 1.0), (0.006, 0.0, 0.0)])
def test_offset_print_scores(dz: float, precision: float, coverage: float) -> None:
    pts = square()
    tp = toolpath(pts)
    beads = beads_along(pts, W / 2, np.array([0, 0, dz]))
    vol = np.full(len(beads), tp.total_volume / len(beads))
    per, total = print_metrics({3: PathDistance(tp, W)}, beads, vol, np.arange(len(beads)) * 0.05,
                               np.full(len(beads), 3), W)
    m = per[3]
    assert m.beads == len(beads)
    assert m.rms_mm == pytest.approx(dz * 1e3, abs=1e-9)
    assert m.max_mm == pytest.approx(dz * 1e3, abs=1e-9)
    assert m.precision == pytest.approx(precision)
    assert m.coverage == pytest.approx(coverage, abs=1e-9)
    assert m.material_ratio == pytest.approx(1.0)
    assert m.print_time_s == pytest.approx((len(beads) - 1) * 0.05)
    assert total.coverage == pytest.approx(m.coverage) and total.rms_mm == pytest.approx(m.rms_mm)


def test_half_printed_chunk_has_half_coverage() -> None:
    pts = np.array([[0, 0, 0], [1, 0, 0]], dtype=float)
    tp = toolpath(pts)
    half = beads_along(np.array([[0, 0, 0], [0.5, 0, 0]], dtype=float), W / 2, np.zeros(3))
    per, _ = print_metrics({0: PathDistance(tp, W)}, half, np.full(len(half), 1e-9),
                           np.zeros(len(half)), np.zeros(len(half), dtype=int), W)
    assert per[0].coverage == pytest.approx(0.5, abs=W)
    assert per[0].precision == 1.0


def test_beads_are_measured_against_their_own_chunk() -> None:
    a = toolpath(np.array([[0, 0, 0], [1, 0, 0]], dtype=float))
    b = toolpath(np.array([[0, 1, 0], [1, 1, 0]], dtype=float))
    beads = np.array([[0.5, 0.0, 0.0]])
    per, total = print_metrics({0: PathDistance(a, W), 1: PathDistance(b, W)}, beads, np.ones(1),
                               np.zeros(1), np.array([1]), W)
    assert per[1].max_mm == pytest.approx(1000.0, abs=W * 250)
    assert per[0].beads == 0 and per[0].coverage == 0.0
    assert total.beads == 1
