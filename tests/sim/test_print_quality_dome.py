"""The print-quality figures on dome chunk 0 (the issue's check): ideal beads moved by known offsets,
a lingering nozzle, and beads laid 2 cm above the part."""

from __future__ import annotations

import numpy as np
import pytest

from aerial_print_env.config import load_config
from aerial_print_env.geometry.builtins import builtin_mesh
from aerial_print_env.geometry.chunker import chunk_mesh
from aerial_print_env.sim.metrics import PathDistance, print_metrics
from aerial_print_env.sim.support import SupportMap
from aerial_print_env.sim.world import ideal_beads
from aerial_print_env.slicing import slice_chunk


@pytest.fixture(scope="module")
def chunk0():
    cfg = load_config()
    plan = chunk_mesh(builtin_mesh(cfg.mesh), cfg)
    chunk = next(c for c in plan.chunks if c.id == 0)
    tp = slice_chunk(chunk, cfg.slicer)
    w = cfg.slicer.bead_width
    path = PathDistance(tp, w)
    centre, vol = ideal_beads(tp, 0.5 * w)
    _, s = path.nearest(centre)  # laid right, each bead's reference is where it lies
    return cfg, tp, path, centre, vol, s


def measure(chunk0, centre, vol=None):
    cfg, _, path, _, ideal_vol, s = chunk0
    vol = ideal_vol if vol is None else vol
    _, m = print_metrics({0: path}, centre, vol, np.arange(len(vol)) * 0.05, np.zeros(len(vol), int),
                         cfg.slicer.bead_width, ref=s, spacing=0.5 * cfg.slicer.bead_width)
    return m


def lateral(chunk0) -> np.ndarray:
    """Each ideal bead's horizontal unit normal to its move: 'sideways' for a bead line."""
    _, tp, path, centre, _, s = chunk0
    seg = np.clip(np.searchsorted(path.arc_start, s, side="right") - 1, 0, len(path.a) - 1)
    d = path.b[seg] - path.a[seg]
    n = np.cross(d, [0.0, 0.0, 1.0])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def test_ideal_beads_score_zero_and_cover_the_plan(chunk0) -> None:
    m = measure(chunk0, chunk0[3])
    assert m.rms_mm < 1e-6 and m.within["within_1mm"] == 1.0
    assert m.coverage > 0.98 and m.extrusion_error < 0.02 and m.material_ratio == pytest.approx(1.0)


@pytest.mark.parametrize("name, expected", [("up 3 mm", 3.0), ("up one layer", 6.0), ("10 mm sideways", 10.0)])
def test_offsets_score_their_size_by_correspondence(chunk0, name: str, expected: float) -> None:
    centre = chunk0[3]
    offset = {"up 3 mm": np.array([0, 0, 0.003]), "up one layer": np.array([0, 0, 0.006]),
              "10 mm sideways": 0.010 * lateral(chunk0)}[name]
    m = measure(chunk0, centre + offset)
    assert m.rms_mm == pytest.approx(expected, rel=0.05)
    if name != "up 3 mm":  # by shape (nearest move) the offset aliases onto the neighbouring layer or line
        assert m.shape_rms_mm < 0.7 * expected


def test_shape_figure_keeps_the_nearest_segment_behaviour(chunk0) -> None:
    centre = chunk0[3]
    up6 = measure(chunk0, centre + [0, 0, 0.006])
    assert up6.shape_rms_mm == pytest.approx(2.67, abs=0.1)  # the old rms_mm of this case


def test_a_lingering_nozzle_shows_as_extrusion_error(chunk0) -> None:
    centre = chunk0[3].copy()
    good = measure(chunk0, centre)
    centre[500:700] = centre[500]  # stood still for a metre of path while the material flowed
    bad = measure(chunk0, centre)
    assert bad.extrusion_error > good.extrusion_error + 0.02


def test_beads_two_centimetres_above_the_part_are_unsupported(chunk0) -> None:
    cfg, tp, _, centre, vol, _ = chunk0
    lo, hi = np.minimum(tp.start.min(0), tp.end.min(0)), np.maximum(tp.start.max(0), tp.end.max(0))
    sup = SupportMap(lo, hi, cfg.slicer.bead_width, cfg.slicer.layer_height)
    layer = np.searchsorted(np.unique(np.round(centre[:, 2], 6)), np.round(centre[:, 2], 6))
    first = layer < layer.max() - 2  # all but the top three layers print right
    sup.settle(centre[first], vol[first])
    drop, unsupported = sup.settle(centre[~first] + [0, 0, 0.02], vol[~first])
    assert unsupported.mean() > 0.99 and drop.max() >= 0.02 - 1e-6
    flags = np.zeros(len(vol), bool)
    flags[~first] = unsupported
    _, m = print_metrics({0: chunk0[2]}, centre, vol, np.zeros(len(vol)), np.zeros(len(vol), int),
                         cfg.slicer.bead_width, unsupported=flags)
    assert m.unsupported == pytest.approx(vol[~first].sum() / vol.sum(), rel=0.01)
