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


def arc_of(pd: PathDistance, beads: np.ndarray) -> np.ndarray:
    """Where each (ideal) bead lies along the path: its correspondence when it was laid right."""
    return pd.nearest(beads)[1]


@pytest.mark.parametrize("dz, precision, coverage", [(0.0, 1.0, 1.0), (0.002, 1.0, 1.0), (0.006, 0.0, 0.0)])
def test_offset_print_scores(dz: float, precision: float, coverage: float) -> None:
    pts = square()
    tp = toolpath(pts)
    pd = PathDistance(tp, W)
    ideal = beads_along(pts, W / 2, np.zeros(3))  # bead centres on the path
    beads = ideal + np.array([0, 0, dz])
    vol = np.full(len(beads), tp.total_volume / len(beads))
    per, total = print_metrics({3: pd}, beads, vol, np.arange(len(beads)) * 0.05, np.full(len(beads), 3), W,
                               ref=arc_of(pd, ideal))
    m = per[3]
    assert m.beads == len(beads)
    assert m.rms_mm == pytest.approx(dz * 1e3, abs=1e-9)
    assert m.shape_rms_mm == pytest.approx(dz * 1e3, abs=1e-9)
    assert m.max_mm == pytest.approx(dz * 1e3, abs=1e-9) and m.p95_mm == pytest.approx(dz * 1e3, abs=1e-9)
    assert m.precision == pytest.approx(precision)
    assert m.within["within_1mm"] == (1.0 if dz <= 0.001 else 0.0)
    assert m.within["within_2p5mm"] == (1.0 if dz <= 0.0025 else 0.0)
    # the beads sit at the starts of their pieces: the last half piece of path has no material
    assert m.coverage == pytest.approx(coverage, abs=0.5 * (W / 2) / 0.8 + 1e-9)
    assert m.extrusion_error < 0.02
    assert m.material_ratio == pytest.approx(1.0)
    assert m.print_time_s == pytest.approx((len(beads) - 1) * 0.05)
    assert total.coverage == pytest.approx(m.coverage) and total.rms_mm == pytest.approx(m.rms_mm)


def test_half_printed_chunk_has_half_coverage_and_misses_half_its_material() -> None:
    pts = np.array([[0, 0, 0], [1, 0, 0]], dtype=float)
    tp = toolpath(pts)
    half = beads_along(np.array([[0, 0, 0], [0.5, 0, 0]], dtype=float), W / 2, np.zeros(3))
    vol = np.full(len(half), 0.5 * tp.total_volume / len(half))
    per, _ = print_metrics({0: PathDistance(tp, W)}, half, vol, np.zeros(len(half)), np.zeros(len(half), dtype=int),
                           W)
    assert per[0].coverage == pytest.approx(0.5, abs=W)
    assert per[0].extrusion_error == pytest.approx(0.5, abs=W)
    assert per[0].precision == 1.0


def layered_wall(layers: int = 4, h: float = 0.006, side: float = 0.2) -> Toolpath:
    """A square wall of ``layers`` layers, one closed loop each, stacked h apart."""
    parts = [toolpath(square(side) + [0, 0, (k + 1) * h]) for k in range(layers)]
    tp = Toolpath.concatenate(parts)
    return Toolpath(tp.start, tp.end, tp.volume, tp.feed, np.repeat(np.arange(layers), 4), tp.kind, tp.tool_axis)


@pytest.mark.parametrize("offset, expected_mm", [((0, 0, 0.003), 3.0), ((0, 0, 0.006), 6.0)])
def test_a_bead_on_the_wrong_layer_scores_the_layer_height(offset: tuple, expected_mm: float) -> None:
    """Correspondence, not nearest neighbour: a whole layer too high is 6 mm off; by shape it is 0."""
    tp = layered_wall()
    pd = PathDistance(tp, W)
    ideal = np.concatenate([beads_along(square() + [0, 0, (k + 1) * 0.006], W / 2, np.zeros(3)) for k in range(4)])
    vol = np.full(len(ideal), tp.total_volume / len(ideal))
    s = arc_of(pd, ideal)
    _, m = print_metrics({0: pd}, ideal + offset, vol, np.zeros(len(ideal)), np.zeros(len(ideal), int), W, ref=s)
    assert m.rms_mm == pytest.approx(expected_mm, rel=0.05)
    if expected_mm == 6.0:  # the top layer's beads float; the others sit exactly on the next layer's path
        assert m.shape_rms_mm == pytest.approx(6.0 * np.sqrt(0.25), rel=0.05)
        assert m.within["within_2p5mm"] == 0.0 and m.coverage < 0.01


def test_volume_weighting_counts_material_not_beads() -> None:
    pts = np.array([[0, 0, 0], [0.2, 0, 0]], dtype=float)
    tp = toolpath(pts)
    pd = PathDistance(tp, W)
    beads = np.array([[0.05, 0.0, 0.0], [0.15, 0.004, 0.0]])
    s = np.array([0.05, 0.15])
    _, m = print_metrics({0: pd}, beads, np.array([1e-9, 3e-9]), np.zeros(2), np.zeros(2, int), W, ref=s)
    assert m.rms_mm == pytest.approx(np.sqrt(0.75) * 4.0)
    assert m.within["within_1mm"] == pytest.approx(0.25) and m.p50_mm == pytest.approx(4.0)


def test_lingering_and_racing_ahead_show_as_extrusion_error() -> None:
    pts = np.array([[0, 0, 0], [0.5, 0, 0]], dtype=float)
    tp = toolpath(pts)
    pd = PathDistance(tp, W)
    ideal = beads_along(pts, W / 2, np.zeros(3)) + [W / 4, 0, 0]
    vol = np.full(len(ideal), tp.total_volume / len(ideal))
    s = arc_of(pd, ideal)
    _, good = print_metrics({0: pd}, ideal, vol, np.zeros(len(ideal)), np.zeros(len(ideal), int), W, ref=s)
    stalled = ideal.copy()
    stalled[20:40] = ideal[20]  # the nozzle stood still for 10 cm of path while the material flowed
    _, bad = print_metrics({0: pd}, stalled, vol, np.zeros(len(ideal)), np.zeros(len(ideal), int), W, ref=s)
    assert good.extrusion_error < 0.01
    # 20 beads' material piled in one 2-bead-width bin: 16 beads too many there, 16 missing elsewhere
    assert bad.extrusion_error == pytest.approx(2 * 16 / 100, abs=0.02)
    # on the line, at the wrong place along it: no deviation (the move is one straight line), all in the distribution
    assert bad.shape_rms_mm == pytest.approx(0.0, abs=1e-9) and bad.rms_mm == pytest.approx(0.0, abs=1e-9)


def test_unknown_correspondence_falls_back_to_shape_and_unsupported_share_is_by_volume() -> None:
    tp = toolpath(square())
    pd = PathDistance(tp, W)
    beads = beads_along(square(), W / 2, np.array([0, 0, 0.001]))
    vol = np.full(len(beads), 1e-9)
    flags = np.zeros(len(beads), bool)
    flags[: len(beads) // 4] = True
    _, m = print_metrics({0: pd}, beads, vol, np.zeros(len(beads)), np.zeros(len(beads), int), W,
                         unsupported=flags)
    assert m.rms_mm == pytest.approx(1.0) and m.unsupported == pytest.approx(0.25, abs=1 / len(beads))


def test_a_planned_stretch_measures_only_that_stretch() -> None:
    pts = np.array([[0, 0, 0], [1, 0, 0]], dtype=float)
    tp = toolpath(pts)
    part = beads_along(np.array([[0.2, 0, 0], [0.6, 0, 0]], dtype=float), W / 2, np.zeros(3)) + [W / 4, 0, 0]
    pd = PathDistance(tp, W, arc=(0.2, 0.6))
    assert pd.planned_volume == pytest.approx(0.4 * tp.total_volume)
    vol = np.full(len(part), pd.planned_volume / len(part))
    _, m = print_metrics({0: pd}, part, vol, np.zeros(len(part)), np.zeros(len(part), int), W,
                         ref=part[:, 0])
    assert m.coverage == pytest.approx(1.0, abs=0.02) and m.extrusion_error < 0.02
    with pytest.raises(ValueError, match="positive length"):
        PathDistance(tp, W, arc=(0.5, 0.5))


def test_beads_are_measured_against_their_own_chunk() -> None:
    a = toolpath(np.array([[0, 0, 0], [1, 0, 0]], dtype=float))
    b = toolpath(np.array([[0, 1, 0], [1, 1, 0]], dtype=float))
    beads = np.array([[0.5, 0.0, 0.0]])
    per, total = print_metrics({0: PathDistance(a, W), 1: PathDistance(b, W)}, beads, np.ones(1),
                               np.zeros(1), np.array([1]), W)
    assert per[1].max_mm == pytest.approx(1000.0, abs=W * 250)
    assert per[0].beads == 0 and per[0].coverage == 0.0
    assert total.beads == 1


def test_within_tolerances_are_configurable_and_named_by_their_value() -> None:
    from aerial_print_env.sim.metrics import within_key

    assert within_key(1.0) == "within_1mm" and within_key(2.5) == "within_2p5mm" and within_key(0.25) == "within_0p25mm"
    tp = toolpath(square())
    beads = beads_along(square(), W / 2, np.array([0, 0, 0.0004]))
    _, m = print_metrics({0: PathDistance(tp, W)}, beads, np.full(len(beads), 1e-9), np.zeros(len(beads)),
                         np.zeros(len(beads), int), W, within_mm=(0.25, 0.5))
    assert m.to_json()["within_0p25mm"] == 0.0 and m.to_json()["within_0p5mm"] == 1.0


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2 ** 32 - 1))
def test_a_path_set_scores_beads_as_bead_deviations(seed: int) -> None:
    """``PathSet.deviations`` (one compiled call for every chunk's beads) gives ``bead_deviations``'
    numbers to the bit, beads with an unknown reference or on a chunk without a path included."""
    from aerial_print_env.sim.metrics import PathSet, bead_deviations

    rng = np.random.default_rng(seed)
    paths = {}
    for cid in range(int(rng.integers(1, 5))):
        pts = np.cumsum(rng.normal(0.0, 0.05, (int(rng.integers(2, 12)), 3)), axis=0)
        paths[10 + cid] = PathDistance(toolpath(pts), W)
    m = int(rng.integers(0, 40))
    chunk = rng.choice([*paths, 99], m)  # 99: no path
    centre = rng.normal(0.0, 0.1, (m, 3))
    ref = rng.uniform(-0.05, 0.5, m)
    ref[rng.random(m) < 0.15] = np.nan
    np.testing.assert_array_equal(PathSet(paths).deviations(centre, chunk, ref),
                                  bead_deviations(paths, centre, chunk, ref))
    known = (chunk != 99) & np.isfinite(ref)
    np.testing.assert_array_equal(PathSet(paths).deviations(centre[known], chunk[known], ref[known]),
                                  bead_deviations(paths, centre[known], chunk[known], ref[known]))
