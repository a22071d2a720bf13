"""Support of fresh material: walls hold, material in the air falls, overhangs up to ~45 degrees print."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.sim.support import SLOTS, SupportMap, footprint

W, H = 0.01, 0.006
VOL = W * H * W / 2  # a bead every half width of a 10 x 6 mm line


def line(y: float, z: float, n: int = 60) -> np.ndarray:
    x = np.arange(n) * W / 2
    return np.c_[x, np.full(n, y), np.full(n, z)]


def site() -> SupportMap:
    return SupportMap(np.array([-0.5, -0.5, 0.0]), np.array([0.5, 0.5, 0.5]), W, H)


def test_a_wall_stands_layer_on_layer() -> None:
    m = site()
    for k in range(6):
        drop, unsupported = m.settle(line(0.0, (k + 1) * H), VOL)
        assert not unsupported.any() and np.all(drop <= 1e-6)  # float32 heights


def test_material_laid_two_centimetres_above_the_part_falls() -> None:
    m = site()
    for k in range(3):
        m.settle(line(0.0, (k + 1) * H), VOL)
    drop, unsupported = m.settle(line(0.0, 3 * H + H + 0.02), VOL)
    assert unsupported.all()
    assert drop[0] == pytest.approx(0.02)
    # and what is printed on top of fallen material has no support either
    _, again = m.settle(line(0.0, 3 * H + 2 * H + 0.02), VOL)
    assert again.all()


def test_a_bead_a_little_high_sags_onto_its_support() -> None:
    m = site()
    m.settle(line(0.0, H), VOL)
    drop, unsupported = m.settle(line(0.0, 2 * H + 0.4 * H), VOL)
    # the first bead closes the gap; the next ones find it filled by their neighbours' sag
    assert not unsupported.any() and drop[0] == pytest.approx(0.4 * H, abs=1e-6)
    assert np.all(drop <= 0.4 * H + 1e-6)


@pytest.mark.parametrize("angle, holds", [(0, True), (30, True), (45, True), (60, False), (80, False)])
def test_overhangs_print_up_to_about_45_degrees(angle: float, holds: bool) -> None:
    m = site()
    dy = H * np.tan(np.radians(angle))
    share = []
    for k in range(6):
        _, unsupported = m.settle(line(k * dy, (k + 1) * H), VOL)
        share.append(unsupported.mean())
    assert share[0] == 0.0  # on the ground
    assert (max(share[1:]) == 0.0) if holds else (min(share[1:]) > 0.9)


def test_a_part_printed_before_holds_and_the_map_resets() -> None:
    m = site()
    m.settle(line(0.0, 0.1), VOL, force=True)  # a prelaid layer high up
    _, unsupported = m.settle(line(0.0, 0.1 + H), VOL)
    assert not unsupported.any()
    m.reset()
    _, unsupported = m.settle(line(0.0, 0.1 + H), VOL)
    assert unsupported.all()


def test_a_line_drawn_in_the_air_is_not_held_up_by_itself() -> None:
    m = site()
    _, unsupported = m.settle(line(0.0, 0.05, n=200), VOL)
    assert unsupported.all()


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_drops_are_finite_and_never_negative(seed: int) -> None:
    rng = np.random.default_rng(seed)
    m = site()
    c = rng.uniform([-0.6, -0.6, -0.01], [0.6, 0.6, 0.1], size=(300, 3))
    drop, unsupported = m.settle(c, VOL)
    assert np.all(np.isfinite(drop)) and np.all(drop >= -1e-12)
    # a bead above everything else falls by its full height above the ground
    lone = np.array([[2.0, 2.0, 0.3]])
    d, u = m.settle(lone, VOL)
    assert u[0] and d[0] == pytest.approx(0.3 - H)


def test_footprint_and_bad_parameters() -> None:
    assert len(footprint(0.5 * W, W / 6)) == 29
    with pytest.raises(ValueError, match="layer height"):
        SupportMap(np.zeros(3), np.ones(3), W, 0.0)
    with pytest.raises(ValueError, match="min_fraction"):
        SupportMap(np.zeros(3), np.ones(3), W, H, min_fraction=0.0)


def test_a_part_filled_at_once_holds_like_one_settled_bead_by_bead() -> None:
    """``fill`` (the part an episode starts on) supports the next layer as settling it would."""
    walls = np.concatenate([line(0.0, (k + 1) * H) for k in range(4)])
    a, b = site(), site()
    a.fill(walls)
    b.settle(walls, VOL, force=True)
    for m in (a, b):
        _, unsupported = m.settle(line(0.0, 5 * H), VOL)
        assert not unsupported.any()
        _, unsupported = m.settle(line(0.0, 5 * H + 0.02), VOL)
        assert unsupported.all()
    a.fill(np.zeros((0, 3)))  # nothing to lay: nothing happens


@pytest.mark.parametrize("lean_deg", [80.0, 85.0])
def test_layers_along_a_tilted_tool_axis_hold_what_planar_layers_drop(lean_deg) -> None:
    """A stack of layers along a tool axis leaning far from vertical, out from the top of a wall into
    the air: each layer rests on the one before it (one layer height back along the axis) and
    holds; read as planar layers (the layer below straight down) the beads out over the air fall."""
    d = np.array([0.0, np.sin(np.radians(lean_deg)), np.cos(np.radians(lean_deg))])
    top = 16 * H
    tilted, planar = site(), site()
    for m in (tilted, planar):
        m.fill(np.concatenate([line(0.0, (k + 1) * H) for k in range(16)]))  # the wall printed before
    first = line(0.0, top + H)
    held_t, held_p = [], []
    for k in range(8):
        beads = first + k * H * d
        _, u_t = tilted.settle(beads, VOL, axis=np.tile(d, (len(beads), 1)))
        _, u_p = planar.settle(beads, VOL)
        held_t.append(not u_t.any())
        held_p.append(not u_p.any())
    assert all(held_t), held_t
    assert not held_p[-1], held_p  # far out over the air, nothing is straight below


def test_a_vertical_axis_is_the_planar_rule() -> None:
    a, b = site(), site()
    up = np.tile([0.0, 0.0, 1.0], (60, 1))
    for k in range(4):
        beads = line(0.004 * k, (k + 1) * H)  # a 34 degree overhang
        np.testing.assert_array_equal(a.settle(beads, VOL)[1], b.settle(beads, VOL, axis=up)[1])


class _DenseMap:
    """The dense map (every cell's intervals in (nx, ny, SLOTS) arrays) the sparse tiled one
    replaced, in plain Python: the reference the tiled kernels must match bead for bead."""

    def __init__(self, m: SupportMap) -> None:
        self.m = m
        self.lo = np.zeros((*m.shape, SLOTS), np.float32)
        self.hi = np.zeros((*m.shape, SLOTS), np.float32)
        self.count = np.zeros(m.shape, np.int8)

    def _insert(self, i: int, j: int, a: float, b: float, join: float = 1e-6) -> None:
        lo, hi, count = self.lo[i, j], self.hi[i, j], self.count
        k = 0
        while k < count[i, j]:
            if a <= hi[k] + join and b >= lo[k] - join:
                a, b = min(a, float(lo[k])), max(b, float(hi[k]))
                last = count[i, j] - 1
                lo[k], hi[k] = lo[last], hi[last]
                count[i, j] = last
            else:
                k += 1
        if count[i, j] == SLOTS:  # full: merge the two intervals with the smallest gap between them
            best, bk, bm = np.inf, 0, 1
            for k in range(count[i, j]):
                for q in range(count[i, j]):
                    if k != q and lo[q] >= hi[k] and lo[q] - hi[k] < best:
                        best, bk, bm = lo[q] - hi[k], k, q
            lo[bk], hi[bk] = min(lo[bk], lo[bm]), max(hi[bk], hi[bm])
            last = count[i, j] - 1
            lo[bm], hi[bm] = lo[last], hi[last]
            count[i, j] = last
        lo[count[i, j]], hi[count[i, j]] = a, b
        count[i, j] += 1

    def _top_below(self, i: int, j: int, bottom: float, below: float) -> float:
        top = 0.0 if bottom >= 0.0 else bottom
        if 0 <= i < self.m.shape[0] and 0 <= j < self.m.shape[1]:
            for k in range(self.count[i, j]):
                if self.lo[i, j, k] < bottom - below:
                    top = max(top, min(float(self.hi[i, j, k]), bottom))
        return top

    def _support(self, ci: int, cj: int, bottom: float) -> tuple[int, float, float]:
        m, n_sup, best, land = self.m, 0, -np.inf, 0.0
        for di, dj in m.query:
            top = self._top_below(ci + di, cj + dj, bottom, 0.25 * m.height)
            land = max(land, top)
            if top >= bottom - m.tolerance * m.height:
                n_sup, best = n_sup + 1, max(best, top)
        return n_sup, best, land

    def settle(self, centres: np.ndarray, volume: np.ndarray, axis: np.ndarray,
               force: bool = False) -> tuple[np.ndarray, np.ndarray]:
        m, h, tol = self.m, self.m.height, self.m.tolerance
        drop, unsupported = np.zeros(len(centres)), np.zeros(len(centres), bool)
        for b, ((cx, cy, z), v, (ax, ay, az)) in enumerate(zip(centres, volume, axis)):
            if not np.isfinite([cx, cy, z]).all():
                drop[b], unsupported[b] = 0.0, True
                continue
            ci, cj = int(np.floor((cx - m.x0) / m.cell)), int(np.floor((cy - m.y0) / m.cell))
            bottom = z - h
            n_sup, best, land = self._support(ci, cj, bottom)
            ok = force or n_sup >= m.min_fraction * len(m.query)
            sag = max(bottom - best, 0.0) if best > -np.inf else 0.0
            if not ok and not (ax == 0.0 and ay == 0.0):
                qi, qj = int(np.floor((cx - h * ax - m.x0) / m.cell)), int(np.floor((cy - h * ay - m.y0) / m.cell))
                n_sup, best, _ = self._support(qi, qj, z - h * az)
                ok = n_sup >= m.min_fraction * len(m.query)
                sag = max(z - h * az - best, 0.0) if best > -np.inf else 0.0
            drop[b], unsupported[b] = (sag, False) if ok else (bottom - land, True)
            for di, dj in m.occupy:
                i, j = ci + di, cj + dj
                if 0 <= i < m.shape[0] and 0 <= j < m.shape[1]:
                    top = self._top_below(i, j, bottom, 0.25 * h)
                    if ok:
                        self._insert(i, j, min(top if top >= bottom - tol * h else bottom, bottom), z)
                    else:
                        self._insert(i, j, top, top + v / (len(m.occupy) * m.cell ** 2))
        return drop, unsupported


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1))
def test_the_tiled_map_settles_as_the_dense_map(seed: int) -> None:
    """Random strokes of beads, on and off the map, planar and along tilted axes, enough to fill
    cells' interval slots: the sparse tiled map gives the dense map's drops and flags exactly."""
    rng = np.random.default_rng(seed)
    m = SupportMap(np.array([-0.05, -0.05, 0.0]), np.array([0.05, 0.05, 0.1]), W, H,
                   tolerance=float(rng.uniform(0.2, 0.8)), min_fraction=float(rng.uniform(0.1, 0.6)))
    dense = _DenseMap(m)
    for _ in range(12):
        k = int(rng.integers(1, 12))
        c = np.c_[rng.uniform(-0.07, 0.07, 2) + np.cumsum(rng.normal(0.0, 0.004, (k, 2)), 0),
                  rng.uniform(0.0, 0.04, k)]
        if rng.random() < 0.1:
            c[0, 2] = np.nan
        v = rng.uniform(0.0, 2 * VOL, k)
        axis = np.tile([0.0, 0.0, 1.0], (k, 1))
        if rng.random() < 0.5:
            axis = axis + rng.normal(0.0, 0.4, (k, 3))
            axis /= np.linalg.norm(axis, axis=1, keepdims=True)
        force = bool(rng.random() < 0.3)  # held wherever it is: intervals with gaps, slots fill and merge
        drop, unsupported = m.settle(c, v, force=force, axis=axis)
        ref_drop, ref_unsupported = dense.settle(c, v, axis, force)
        np.testing.assert_array_equal(drop, ref_drop)
        np.testing.assert_array_equal(unsupported, ref_unsupported)


def test_the_map_holds_tiles_only_where_material_lies() -> None:
    """A 10 m site printed along one 1 m line holds a few dozen tiles, not the site's thousands;
    a reset empties it, and the pool grows as the print needs."""
    m = SupportMap(np.array([-5.0, -5.0, 0.0]), np.array([5.0, 5.0, 1.0]), W, H)
    tiles = m.tiles.size
    for k in range(4):
        m.settle(line(0.0, (k + 1) * H, n=200), VOL)
    assert 0 < m.tiles_used < 0.01 * tiles, (m.tiles_used, tiles)
    m.reset()
    assert m.tiles_used == 0
    _, unsupported = m.settle(line(0.0, 0.1), VOL)
    assert unsupported.all()  # nothing left of the old part to stand on
