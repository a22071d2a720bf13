"""The chunker's multi-DoF overhang term: its definition on small cases, its prediction, and the search with it."""

from __future__ import annotations

import math
from dataclasses import replace

import manifold3d
import numpy as np
import pytest
import shapely

from aerial_print_env.config import SearchConfig, load_config
from aerial_print_env.config.slicer import SlicerConfig
from aerial_print_env.geometry import builtin_mesh, chunk_mesh
from aerial_print_env.geometry import search as search_module
from aerial_print_env.geometry.chunker import plan_from_search
from aerial_print_env.geometry.cut import Piece, cut_solid
from aerial_print_env.geometry.meshes import to_manifold
from aerial_print_env.geometry.normals import plane_offsets, sample_normals
from aerial_print_env.geometry.overhang import candidate_directions, exposed_mask, overhang_mask, plan_builds
from aerial_print_env.geometry.overhang_term import OverhangModel, fraction_below

NORMALS = sample_normals(25, math.radians(45))


def _model(solid: manifold3d.Manifold, max_tilt_deg: float = 10.0) -> OverhangModel:
    return OverhangModel.of(solid, 1.0, NORMALS, 45.0, math.radians(max_tilt_deg), 8, 2)


def _cantilever() -> manifold3d.Manifold:
    """A column (0.2 m square, 0.4 m tall) with an arm reaching 0.4 m out at its top (z 0.3 to 0.4)."""
    column = manifold3d.Manifold.cube((0.2, 0.2, 0.4))
    arm = manifold3d.Manifold.cube((0.4, 0.2, 0.1)).translate((0.2, 0.0, 0.3))
    return column + arm


def _cut(model: OverhangModel, piece: Piece, normal: np.ndarray, offset: float) -> tuple[Piece, ...]:
    res = cut_solid(piece.solid, normal, offset)
    assert res.ok
    unit = tuple(map(float, normal / np.linalg.norm(normal)))
    for side, pieces in ((-1, res.negative), (1, res.positive)):
        for p in pieces:
            model.register(p, model.bounds(piece) + ((unit, float(offset), side),))
    return res.negative + res.positive


def test_a_cube_on_the_ground_has_no_overhang() -> None:
    cube = Piece.of(manifold3d.Manifold.cube((0.3, 0.3, 0.3)))
    model = _model(cube.solid)
    model.register(cube, ())
    assert model.value(cube) == 0.0
    assert model.term(model.total([cube])) == 0.0
    up = np.array([0.0, 0.0, 1.0])
    assert model.total(_cut(model, cube, up, 0.1)) == 0.0  # the cut faces rest on each other


def test_a_cut_under_the_arm_supports_it_and_one_below_does_not() -> None:
    solid = _cantilever()
    root = Piece.of(solid)
    model = _model(solid)
    model.register(root, ())
    arm_underside = 0.4 * 0.2  # m^2, a ceiling: overhangs for every build direction up to 10 deg
    assert model.value(root) == pytest.approx(arm_underside, rel=1e-9)
    up = np.array([0.0, 0.0, 1.0])
    at_underside = model.total(_cut(model, root, up, 0.3))
    below_it = model.total(_cut(model, root, up, 0.15))
    assert at_underside == pytest.approx(0.0, abs=1e-12)
    assert below_it == pytest.approx(arm_underside, rel=1e-9)
    assert below_it > at_underside
    # the prediction from the root's triangles says the same before cutting
    side_below, side_above = model.split(root, np.array([0, 0]), np.array([0.3, 0.15]))
    assert np.allclose(side_below + side_above, [at_underside, below_it], atol=1e-12)


def test_a_wide_tilt_limit_prints_the_cantilever_sideways() -> None:
    """Cones up to 45 deg put the arm's underside at the overhang limit, printable: nothing overhangs."""
    solid = _cantilever()
    root = Piece.of(solid)
    model = _model(solid, max_tilt_deg=45.0)
    model.register(root, ())
    assert model.value(root) == pytest.approx(0.0, abs=1e-12)


def test_fraction_below_is_the_exact_area_below() -> None:
    rng = np.random.default_rng(3)
    tri = rng.normal(size=(40, 3, 3))
    n = np.array([0.3, -0.2, 0.9])
    n /= np.linalg.norm(n)
    heights = tri @ n
    offsets = np.linspace(heights.min() - 0.1, heights.max() + 0.1, 13)
    frac = fraction_below(heights, offsets, np.ones(len(tri), bool))
    for i, t in enumerate(tri):
        # area in the triangle's own plane: the part below is the polygon clipped by the half-space
        e1, e2 = t[1] - t[0], t[2] - t[0]
        normal = np.cross(e1, e2)
        u = e1 / np.linalg.norm(e1)
        v = np.cross(normal / np.linalg.norm(normal), u)
        poly = shapely.Polygon((t - t[0]) @ np.stack([u, v], axis=1))
        for j, off in enumerate(offsets):
            # the half-space n.x <= off in the triangle's coordinates: a.p <= b
            a = np.array([n @ u, n @ v])
            b = off - n @ t[0]
            big = 1e3
            if np.linalg.norm(a) < 1e-12:
                expect = 1.0 if b >= 0 else 0.0
            else:
                a_hat = a / np.linalg.norm(a)
                p0 = a_hat * b / np.linalg.norm(a)
                side = np.array([-a_hat[1], a_hat[0]])
                half = shapely.Polygon([p0 + big * side, p0 - big * side, p0 - big * side - big * a_hat,
                                        p0 + big * side - big * a_hat])
                expect = poly.intersection(half).area / poly.area
            assert frac[i, j] == pytest.approx(expect, abs=1e-7)
    flat = np.zeros((2, 3))
    assert fraction_below(flat, np.array([-1.0, 0.0, 1.0]), np.array([True, False])).tolist() == [
        [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]]  # in the plane: below when it faces up


@pytest.mark.parametrize("name", ["bridge", "arch"])
def test_the_prediction_is_exact_when_both_sides_stay_connected(name: str) -> None:
    solid = to_manifold(builtin_mesh(name))
    model = _model(solid)
    root = Piece.of(solid)
    model.register(root, ())
    verts = np.asarray(solid.to_mesh64().vert_properties)[:, :3]
    idx = np.concatenate([np.full(len(plane_offsets(verts, n, 4, 1e-4)), i) for i, n in enumerate(NORMALS)])
    off = np.concatenate([plane_offsets(verts, n, 4, 1e-4) for n in NORMALS])
    side_below, side_above = model.split(root, idx, off)
    connected = 0
    for i, d, pb, pa in zip(idx, off, side_below, side_above):
        res = cut_solid(solid, NORMALS[i], d)
        if not res.ok:
            continue
        for side, pieces in ((-1, res.negative), (1, res.positive)):
            for p in pieces:
                model.register(p, ((tuple(NORMALS[i]), float(d), side),))
        below, above = model.total(res.negative), model.total(res.positive)
        assert below + above <= pb + pa + 1e-12  # pieces that fall apart do at least as well
        if len(res.negative) == len(res.positive) == 1:
            connected += 1
            assert (below, above) == pytest.approx((pb, pa), abs=1e-12)
    assert connected > 20


def _definition(chunk, tilt_rad: float) -> float:
    """The term's definition on a plan's chunk, from overhang.py: the least overhang of the faces on no
    cut plane and not on the ground, over the auto mode's candidates."""
    free = np.where(exposed_mask(chunk), chunk.mesh.area_faces, 0.0)
    ground = (chunk.mesh.vertices[chunk.mesh.faces][:, :, 2] < 1e-6).all(axis=1) & (chunk.mesh.face_normals[:, 2] < 0)
    free[ground] = 0.0
    return min(float(free[overhang_mask(chunk.mesh.face_normals, d, math.radians(45.0))].sum())
               for _, d in candidate_directions(chunk, tilt_rad))


def test_the_searched_tree_scores_its_chunks_by_the_definition() -> None:
    config = load_config("bridge", overrides={"search": {"weight_overhang": 1.0},
                                              "slicer": {"auto_max_tilt_deg": 10.0}})
    mesh = builtin_mesh("bridge")
    result = search_module.beam_search(to_manifold(mesh), config.fleet, config.search, slicer=config.slicer)
    plan = plan_from_search(result, float(mesh.volume), 0.0, 0, config.fleet.capacities_m3)
    expect = sum(_definition(c, math.radians(10.0)) for c in plan.chunks)
    assert result.tree.overhang == pytest.approx(expect, abs=1e-9)


# The bridge's plan with its shipped config before the overhang term existed (weight 0 must keep it).
BRIDGE_COST = 8.125260144461311e-05
BRIDGE_VOLUMES = [0.003952552584013624, 0.003953381929662827, 0.003953381935592901, 0.0039533819355929015,
                  0.0039531745962155555]


def test_weight_zero_computes_nothing_and_keeps_the_plan(monkeypatch: pytest.MonkeyPatch) -> None:
    assert SearchConfig().weight_overhang == 0.0

    def refuse(*args, **kwargs):
        raise AssertionError("the overhang term was built with its weight 0")

    monkeypatch.setattr(search_module.OverhangModel, "of", refuse)
    plan = chunk_mesh(builtin_mesh("bridge"), load_config("bridge", overrides={"search": {"weight_overhang": 0.0}}))
    assert plan.cost == BRIDGE_COST
    assert plan.volumes_m3.tolist() == BRIDGE_VOLUMES


def _auto_overhang(plan, slicer: SlicerConfig) -> float:
    return sum(b.chosen.overhang_m2 for b in plan_builds(plan, replace(slicer, mode="auto")).values())


@pytest.mark.parametrize("tilt", [0.0, 20.0])
def test_the_term_does_not_add_overhang_on_the_bridge(tilt: float) -> None:
    """With the term on, the plan's unsupported overhang in the auto build directions is not larger (with the
    cones capped at 20 deg the plain plan leaves the soffit's apex overhanging; the term's cuts support it)."""
    plans = {}
    for weight in (0.0, 0.5):
        config = load_config("bridge", overrides={"search": {"weight_overhang": weight},
                                                  "slicer": {"auto_max_tilt_deg": tilt}})
        plans[weight] = (chunk_mesh(builtin_mesh("bridge"), config), config.slicer)
    off, on = (_auto_overhang(*plans[w]) for w in (0.0, 0.5))
    assert on <= off + 1e-12
    assert len(plans[0.5][0].chunks) == len(plans[0.0][0].chunks)
    if tilt == 20.0:
        assert off > 5e-3 and on < 0.5 * off
