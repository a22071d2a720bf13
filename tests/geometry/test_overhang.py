"""Overhang analysis on shapes with known answers; support by the ground, the base cut and earlier chunks."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from aerial_print_env.config import ConfigError, SlicerConfig, load_config
from aerial_print_env.geometry.overhang import (
    annotate_plan,
    candidate_directions,
    choose_build,
    exposed_mask,
    plan_builds,
    score_direction,
    supported_area,
    unsupported_overhang_area,
)
from aerial_print_env.geometry.plan import BSPNode, Chunk, ChunkPlan, Plane
from aerial_print_env.geometry.plan_io import load_plan, save_plan, update_builds

Y = 0.15  # m, depth of every test solid


def _chunk(mesh: trimesh.Trimesh, cid: int = 0, base: Plane | None = None,
           bounds: tuple[tuple[Plane, int], ...] = ()) -> Chunk:
    return Chunk(id=cid, mesh=mesh, volume_m3=float(mesh.volume), order=cid, base_plane=base, bounds=bounds)


def _box(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> trimesh.Trimesh:
    lo_a, hi_a = np.asarray(lo), np.asarray(hi)
    mesh = trimesh.creation.box(extents=hi_a - lo_a)
    mesh.apply_translation((lo_a + hi_a) / 2)
    return mesh


@pytest.fixture
def tilted_chunk() -> Chunk:
    """The part of a 0.3 x 0.2 x 0.2 m box above a tilted plane (not reaching the ground): it rests on that cut."""
    import manifold3d

    from aerial_print_env.geometry.meshes import from_manifold

    n = np.array([0.3, 0.1, 1.0]) / np.linalg.norm([0.3, 0.1, 1.0])
    p = np.array([0.0, 0.0, 0.10])  # the plane spans z 0.045..0.155 over the box, whose bottom is at 0.02
    solid = manifold3d.Manifold.cube((0.3, 0.2, 0.2), center=True).translate((0.0, 0.0, 0.12))
    mesh = from_manifold(solid.trim_by_plane(tuple(n), float(n @ p)))
    plane = Plane(tuple(n), tuple(p))
    return _chunk(mesh, cid=2, base=plane, bounds=((plane, 1),))


def _wedge(lean_deg: float, width: float = 0.10, height: float = 0.10) -> trimesh.Trimesh:
    """A prism on the ground: vertical left side, right side leaning out by ``lean_deg`` from vertical."""
    top = width + height * math.tan(math.radians(lean_deg))
    xz = [(0, 0), (width, 0), (top, height), (0, height)]
    pts = [(x, y, z) for x, z in xz for y in (0.0, Y)]
    return trimesh.convex.convex_hull(np.array(pts, dtype=float))


def _wedge_face_area(lean_deg: float, height: float = 0.10) -> float:
    return height / math.cos(math.radians(lean_deg)) * Y


def test_cube_on_the_ground_has_no_overhang() -> None:
    assert unsupported_overhang_area(_chunk(_box((0, 0, 0), (0.2, Y, 0.1)))) == pytest.approx(0.0, abs=1e-12)


def test_cube_in_the_air_overhangs_by_its_bottom_face() -> None:
    chunk = _chunk(_box((0, 0, 0.3), (0.2, Y, 0.4)))
    assert unsupported_overhang_area(chunk) == pytest.approx(0.2 * Y, rel=1e-9)
    # layers along -z would put the top face over nothing instead; along +x no face looks down 45 deg or more
    assert unsupported_overhang_area(chunk, (0.0, 0.0, -1.0)) == pytest.approx(0.2 * Y, rel=1e-9)
    assert unsupported_overhang_area(chunk, (1.0, 0.0, 0.0)) == pytest.approx(0.1 * Y, rel=1e-9)


@pytest.mark.parametrize("lean, overhangs", [(60.0, True), (30.0, False), (44.0, False), (46.0, True)])
def test_wedge_overhangs_beyond_the_limit(lean: float, overhangs: bool) -> None:
    area = unsupported_overhang_area(_chunk(_wedge(lean)), limit_deg=45.0)
    assert area == pytest.approx(_wedge_face_area(lean) if overhangs else 0.0, rel=1e-9, abs=1e-12)


def test_overhang_limit_is_configurable() -> None:
    chunk = _chunk(_wedge(60.0))
    assert unsupported_overhang_area(chunk, limit_deg=65.0) == 0.0
    assert unsupported_overhang_area(chunk, limit_deg=20.0) == pytest.approx(_wedge_face_area(60.0), rel=1e-9)


def test_faces_on_the_base_plane_are_excluded(tilted_chunk: Chunk) -> None:
    from aerial_print_env.geometry.chunker import resting_area

    footprint = resting_area(tilted_chunk.mesh, tilted_chunk.base_plane)
    assert footprint > 0.03
    assert unsupported_overhang_area(tilted_chunk) == pytest.approx(0.0, abs=1e-12)
    floating = Chunk(id=2, mesh=tilted_chunk.mesh, volume_m3=tilted_chunk.volume_m3, order=2, base_plane=None)
    assert unsupported_overhang_area(floating) == pytest.approx(footprint, rel=1e-9)
    assert supported_area(tilted_chunk).sum() == pytest.approx(footprint, rel=1e-9)


CUT = Plane((0.0, 0.0, 1.0), (0.0, 0.0, 0.1))


def _stack() -> tuple[Chunk, Chunk]:
    """A 0.2 m wide block on the ground and a 0.4 m wide slab on its top (base_plane None: no base rule)."""
    lower = _chunk(_box((0, 0, 0), (0.2, Y, 0.1)), cid=0, bounds=((CUT, -1),))
    upper = _chunk(_box((-0.1, 0, 0.1), (0.3, Y, 0.2)), cid=1, bounds=((CUT, 1),))
    return lower, upper


def test_earlier_chunk_supports_only_what_it_covers() -> None:
    lower, upper = _stack()
    assert unsupported_overhang_area(upper) == pytest.approx(0.4 * Y, rel=1e-9)
    assert unsupported_overhang_area(upper, earlier=(lower,)) == pytest.approx(0.2 * Y, rel=1e-6)
    assert supported_area(upper, (lower,)).sum() == pytest.approx(0.2 * Y, rel=1e-6)
    # a chunk on the cut elsewhere (not under the slab) supports nothing; one far away is skipped
    aside = _chunk(_box((0.5, 0, 0), (0.7, Y, 0.1)), cid=5, bounds=((CUT, -1),))
    far = _chunk(_box((0, 0, 0.5), (0.2, Y, 0.6)), cid=6)
    assert unsupported_overhang_area(upper, earlier=(aside, far)) == pytest.approx(0.4 * Y, rel=1e-9)


def test_print_order_decides_who_supports_whom() -> None:
    lower, upper = _stack()
    tree = BSPNode(plane=CUT, negative=(BSPNode(chunk_id=0),), positive=(BSPNode(chunk_id=1),))

    def plan(order_lower: int, order_upper: int) -> ChunkPlan:
        a = Chunk(id=0, mesh=lower.mesh, volume_m3=lower.volume_m3, order=order_lower, bounds=lower.bounds)
        b = Chunk(id=1, mesh=upper.mesh, volume_m3=upper.volume_m3, order=order_upper, bounds=upper.bounds)
        return ChunkPlan(chunks=(a, b), tree=tree, feasible=True, cost=0.0, cv=0.0, mesh_volume_m3=1.0,
                         capacities_m3=(1.0,), phi_max=0.7)

    cfg = SlicerConfig()
    right = plan_builds(plan(0, 1), cfg)
    assert right[1].chosen.overhang_m2 == pytest.approx(0.2 * Y, rel=1e-6)
    assert right[1].supported_m2 == pytest.approx(0.2 * Y, rel=1e-6)
    wrong = plan_builds(plan(1, 0), cfg)  # the slab first: nothing is under it yet
    assert wrong[1].chosen.overhang_m2 == pytest.approx(0.4 * Y, rel=1e-9)
    assert wrong[0].chosen.overhang_m2 == pytest.approx(0.0, abs=1e-12)


def test_cut_faces_are_not_finished_surface() -> None:
    lower, upper = _stack()
    exposed = exposed_mask(upper)
    on_cut = np.abs(upper.mesh.vertices[upper.mesh.faces][..., 2] - 0.1).max(axis=1) < 1e-9
    assert on_cut.any() and not exposed[on_cut].any() and exposed[~on_cut].all()


def test_staircase_is_the_mean_cusp_height() -> None:
    h = 0.006
    box = _chunk(_box((0, 0, 0), (0.2, Y, 0.1)))
    sup = supported_area(box)
    planar = score_direction(box, sup, np.array([0.0, 0.0, 1.0]), math.radians(45), h)
    assert planar.staircase_m == pytest.approx(0.0, abs=1e-15)  # vertical walls, exact top
    tilt = math.radians(30)
    d = np.array([math.sin(tilt), 0.0, math.cos(tilt)])
    tilted = score_direction(box, sup, d, math.radians(45), h)
    sides_x, sides_y, top = 2 * 0.1 * Y, 2 * 0.2 * 0.1, 0.2 * Y  # cusp h sin(30) on the x walls, h cos(30) on top
    expected = h * (sides_x * math.sin(tilt) + top * math.cos(tilt)) / (sides_x + sides_y + top)
    assert tilted.staircase_m == pytest.approx(expected, rel=1e-9)
    assert tilted.overhang_m2 == 0.0


def test_candidates_lie_on_cones_within_the_tilt_limit(tilted_chunk: Chunk) -> None:
    cands = candidate_directions(tilted_chunk, math.radians(40), cone_directions=6, cone_rings=2)
    assert [n for n, _ in cands[:2]] == ["planar", "base-parallel"]
    assert len(cands) == 2 + 12
    tilts = sorted({round(math.degrees(math.acos(d[2])), 6) for _, d in cands[2:]})
    assert tilts == [20.0, 40.0]
    assert all(np.linalg.norm(d) == pytest.approx(1.0) for _, d in cands)
    assert len(candidate_directions(tilted_chunk, 0.7, cone_directions=0)) == 2


def test_auto_tilts_towards_a_steep_overhang() -> None:
    chunk = _chunk(_wedge(60.0))
    build = choose_build(chunk, SlicerConfig(mode="auto"))
    assert build.candidate("planar").overhang_m2 == pytest.approx(_wedge_face_area(60.0), rel=1e-9)
    assert build.chosen.overhang_m2 == 0.0
    assert build.chosen.direction[0] > 0.2  # leaning towards the overhang, +x
    assert build.chosen.tilt_deg <= 45.0 + 1e-9


def test_auto_keeps_planar_when_nothing_is_gained() -> None:
    build = choose_build(_chunk(_box((0, 0, 0), (0.2, Y, 0.1))), SlicerConfig(mode="auto"))
    assert build.chosen.name == "planar" and build.chosen.direction == (0.0, 0.0, 1.0)


def test_auto_picks_base_parallel_when_it_removes_the_overhang() -> None:
    """A block standing at 50 deg on a tilted cut: one side leans out 50 deg for horizontal layers."""
    tilt = math.radians(50)
    mesh = _box((-0.05, 0, 0), (0.05, Y, 0.1))
    mesh.apply_transform(trimesh.transformations.rotation_matrix(tilt, (0, 1, 0)))
    mesh.apply_translation((0, 0, 0.5))
    n = (math.sin(tilt), 0.0, math.cos(tilt))
    chunk = _chunk(mesh, base=Plane(n, (0.0, 0.0, 0.5)), bounds=((Plane(n, (0.0, 0.0, 0.5)), 1),))
    cfg = SlicerConfig(mode="auto", auto_cone_directions=0)
    build = choose_build(chunk, cfg)
    assert build.candidate("planar").overhang_m2 == pytest.approx(0.1 * Y, rel=1e-6)
    assert build.chosen.name == "base-parallel" and build.chosen.overhang_m2 == 0.0
    fixed = choose_build(chunk, SlicerConfig(mode="planar"))
    assert fixed.chosen.name == "planar" and [c.name for c in fixed.candidates] == ["planar", "base-parallel"]


def test_auto_max_tilt_overrides_the_plans_limit() -> None:
    chunk = _chunk(_wedge(60.0))
    narrow = choose_build(chunk, SlicerConfig(mode="auto", auto_max_tilt_deg=10.0), max_tilt_rad=0.8)
    assert max(c.tilt_deg for c in narrow.candidates) == pytest.approx(10.0)
    assert narrow.chosen.overhang_m2 > 0  # 10 deg cannot bring a 60 deg lean under 45 deg
    wide = choose_build(chunk, SlicerConfig(mode="auto"), max_tilt_rad=math.radians(30))
    assert max(c.tilt_deg for c in wide.candidates) == pytest.approx(30.0)


def _two_chunk_plan() -> ChunkPlan:
    lower, upper = _stack()
    tree = BSPNode(plane=CUT, negative=(BSPNode(chunk_id=0),), positive=(BSPNode(chunk_id=1),))
    return ChunkPlan(chunks=(lower, upper), tree=tree, feasible=True, cost=0.0, cv=0.0, mesh_volume_m3=0.01,
                     capacities_m3=(0.004, 0.004), phi_max=0.7)


def test_plan_json_round_trip_with_build(tmp_path) -> None:
    plan = annotate_plan(_two_chunk_plan(), SlicerConfig(mode="auto"))
    save_plan(plan, tmp_path)
    back = load_plan(tmp_path)
    for a, b in zip(plan.chunks, back.chunks):
        assert b.build == a.build
    assert back.chunks[1].build.mode == "auto" and len(back.chunks[1].build.candidates) == 2 + 16
    # the slab's free underside is flat: no tilt within the plan's phi_max (0.7 rad) lifts it off the limit
    assert back.chunks[1].build.chosen.overhang_m2 == pytest.approx(0.2 * Y, rel=1e-6)
    # the analysis of the loaded plan (single-precision STL) agrees with the one in memory
    again = plan_builds(back, SlicerConfig(mode="auto"))
    assert again[1].chosen.overhang_m2 == pytest.approx(plan.chunks[1].build.chosen.overhang_m2, rel=1e-5)


def test_older_plan_json_reads_without_build(tmp_path) -> None:
    save_plan(_two_chunk_plan(), tmp_path)
    text = (tmp_path / "plan.json").read_text()
    assert '"build"' not in text
    assert all(c.build is None for c in load_plan(tmp_path).chunks)
    builds = plan_builds(_two_chunk_plan(), SlicerConfig(mode="planar"))
    update_builds(tmp_path, builds)
    assert load_plan(tmp_path).chunks[1].build == builds[1]
    with pytest.raises(ValueError, match="chunks"):
        update_builds(tmp_path, {7: builds[0]})


@pytest.mark.parametrize(
    "override, pattern",
    [
        ({"mode": "tilted"}, r"slicer\.mode' must be one of \['planar', 'base-parallel', 'auto'\]"),
        ({"overhang_limit_deg": 0.0}, r"slicer\.overhang_limit_deg' must be > 0"),
        ({"overhang_limit_deg": 90.0}, r"slicer\.overhang_limit_deg' must be < 90"),
        ({"auto_cone_directions": -1}, r"slicer\.auto_cone_directions' must be >= 0"),
        ({"auto_cone_directions": 2.5}, r"slicer\.auto_cone_directions' must be an integer"),
        ({"auto_cone_rings": 0}, r"slicer\.auto_cone_rings' must be >= 1"),
        ({"auto_max_tilt_deg": 90.0}, r"slicer\.auto_max_tilt_deg' must be < 90"),
        ({"auto_max_tilt_deg": -5.0}, r"slicer\.auto_max_tilt_deg' must be >= 0"),
    ],
)
def test_bad_overhang_settings_are_refused(override: dict, pattern: str) -> None:
    with pytest.raises(ConfigError, match=pattern):
        load_config(None, {"slicer": override})
