"""The built-in slicer on chunks built in memory: containment, layer counts, wall lengths, material, modes."""

from __future__ import annotations

import math

import manifold3d
import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.config.slicer import SlicerConfig
from aerial_print_env.geometry.plan import Chunk, Plane
from aerial_print_env.slicing.errors import SlicerError
from aerial_print_env.slicing.layers import layer_frame, layer_tops, slice_layers
from aerial_print_env.slicing.slicer import slice_chunk
from aerial_print_env.slicing.toolpath import MoveType


CHUNKS = ["box_chunk", "cylinder_chunk", "tilted_chunk", "ring_chunk", "shell_chunk"]


def _extrusion_points(tp) -> np.ndarray:
    m = tp.extruding
    return np.concatenate([tp.start[m], tp.end[m]])


@pytest.mark.parametrize("mode", ["planar", "base-parallel"])
@pytest.mark.parametrize("name", CHUNKS)
def test_every_extrusion_point_lies_in_its_chunk(name: str, mode: str, request) -> None:
    chunk: Chunk = request.getfixturevalue(name)
    cfg = SlicerConfig(mode=mode)
    tp = slice_chunk(chunk, cfg)
    pts = _extrusion_points(tp)
    pts = pts[np.random.default_rng(0).choice(len(pts), size=min(len(pts), 1500), replace=False)]
    depth = trimesh.proximity.signed_distance(chunk.mesh, pts)  # > 0 inside
    assert depth.min() >= -cfg.bead_width / 2 - 1e-9


@pytest.mark.parametrize("name", CHUNKS)
def test_layer_count_is_height_over_layer_height(name: str, request) -> None:
    chunk: Chunk = request.getfixturevalue(name)
    tp = slice_chunk(chunk, SlicerConfig())
    height = float(np.ptp(chunk.mesh.vertices[:, 2]))
    expected = math.ceil(height / 0.006 - 1e-6)
    assert len(slice_layers(chunk, "planar", 0.006, 0.006)) == expected
    assert np.all(np.diff(tp.layer) >= 0)
    if name == "shell_chunk":  # the lowest sliver of its tilted base is narrower than a bead: no material
        assert tp.n_layers == expected - 1 and tp.layer.max() == expected - 2
    else:
        assert tp.n_layers == expected


def test_walls_only_box_layer_has_the_offset_perimeter(box_chunk: Chunk) -> None:
    w = 0.01
    tp = slice_chunk(box_chunk, SlicerConfig(walls=2, infill_density=0.0, bead_width=w))
    assert not np.any(tp.kind == MoveType.FILL)
    for layer in range(tp.n_layers):
        on = tp.layer == layer
        outer = tp.length[on & (tp.kind == MoveType.WALL_OUTER)].sum()
        inner = tp.length[on & (tp.kind == MoveType.WALL_INNER)].sum()
        assert outer == pytest.approx(2 * (0.20 - w) + 2 * (0.15 - w), rel=1e-9)
        assert inner == pytest.approx(2 * (0.20 - 3 * w) + 2 * (0.15 - 3 * w), rel=1e-9)


@pytest.mark.parametrize("mode", ["planar", "base-parallel"])
@pytest.mark.parametrize("name", CHUNKS)
def test_solid_infill_material_is_the_chunk_volume(name: str, mode: str, request) -> None:
    chunk: Chunk = request.getfixturevalue(name)
    tp = slice_chunk(chunk, SlicerConfig(mode=mode, infill_density=1.0))
    assert tp.total_volume == pytest.approx(chunk.mesh.volume, rel=0.03)


@pytest.mark.parametrize("density", [0.2, 0.5])
def test_sparse_infill_material_matches_the_density(box_chunk: Chunk, density: float) -> None:
    w, h, a, b = 0.01, 0.006, 0.20, 0.15
    tp = slice_chunk(box_chunk, SlicerConfig(walls=2, infill_density=density))
    walls = (2 * (a - w) + 2 * (b - w) + 2 * (a - 3 * w) + 2 * (b - 3 * w)) * w * h
    infill = density * (a - 4 * w) * (b - 4 * w) * h
    n = tp.n_layers
    assert tp.volume[tp.kind != MoveType.FILL].sum() == pytest.approx(n * walls, rel=1e-9)
    assert tp.volume[tp.kind == MoveType.FILL].sum() == pytest.approx(n * infill, rel=0.05)
    assert tp.total_volume == pytest.approx(n * (walls + infill), rel=0.03)


def test_material_per_move_is_bead_times_layer_times_length(cylinder_chunk: Chunk) -> None:
    cfg = SlicerConfig(first_layer_height=0.004)
    tp = slice_chunk(cylinder_chunk, cfg)
    tops, thick = layer_tops(0.09, cfg.layer_height, cfg.first_layer_height)
    m = tp.extruding
    assert np.allclose(tp.volume[m], tp.length[m] * cfg.bead_width * thick[tp.layer[m]])
    assert np.all(tp.volume[tp.kind == MoveType.TRAVEL] == 0)
    z = tp.end[m][:, 2] - 0.0
    assert np.allclose(z, tops[tp.layer[m]])


def test_moves_are_contiguous_and_feeds_follow_the_config(ring_chunk: Chunk) -> None:
    cfg = SlicerConfig(print_speed=0.08, first_layer_speed=0.03, travel_speed=0.25)
    tp = slice_chunk(ring_chunk, cfg)
    assert np.array_equal(tp.start[1:], tp.end[:-1])
    assert np.all(tp.length > 0)
    travel = tp.kind == MoveType.TRAVEL
    assert np.all(tp.feed[travel] == 0.25)
    assert np.all(tp.feed[~travel & (tp.layer == 0)] == 0.03)
    assert np.all(tp.feed[~travel & (tp.layer > 0)] == 0.08)
    assert np.all(tp.tool_axis == [0.0, 0.0, 1.0])


def test_travel_is_a_small_share_of_the_path(cylinder_chunk: Chunk) -> None:
    tp = slice_chunk(cylinder_chunk, SlicerConfig())
    travel = tp.length[tp.kind == MoveType.TRAVEL].sum()
    assert travel < 0.1 * tp.length[tp.extruding].sum()


def test_base_parallel_layers_follow_the_base_with_its_normal_as_tool_axis(tilted_chunk: Chunk) -> None:
    tp = slice_chunk(tilted_chunk, SlicerConfig(mode="base-parallel"))
    assert np.allclose(tp.tool_axis, tilted_chunk.base_plane.n)
    frame = layer_frame(tilted_chunk, "base-parallel")
    local = frame.to_local(tp.end[tp.extruding])
    height = np.ptp(frame.to_local(tilted_chunk.mesh.vertices)[:, 2])
    tops, _ = layer_tops(height, 0.006, 0.006)
    assert np.allclose(local[:, 2], tops[tp.layer[tp.extruding]])


def test_planar_tilted_chunk_starts_at_its_lowest_point(tilted_chunk: Chunk) -> None:
    tp = slice_chunk(tilted_chunk, SlicerConfig())
    zmin = tilted_chunk.mesh.vertices[:, 2].min()
    assert tp.end[tp.layer == 0][:, 2] == pytest.approx(zmin + 0.006)


def test_wall_order_inner_first_prints_the_outer_wall_last(box_chunk: Chunk) -> None:
    tp = slice_chunk(box_chunk, SlicerConfig(wall_order="inner-first", infill_density=0.0))
    kinds = tp.kind[(tp.layer == 0) & tp.extruding]
    assert kinds[0] == MoveType.WALL_INNER and kinds[-1] == MoveType.WALL_OUTER


def test_a_chunk_thinner_than_a_bead_is_a_clear_error(make_chunk, make_box) -> None:
    with pytest.raises(SlicerError, match="no printable path"):
        slice_chunk(make_chunk(make_box(0.2, 0.004, 0.05)), SlicerConfig())


def test_empty_chunk_is_a_clear_error(make_chunk) -> None:
    with pytest.raises(SlicerError, match="empty"):
        slice_chunk(make_chunk(trimesh.Trimesh()), SlicerConfig())
    assert issubclass(SlicerError, ValueError)


@settings(max_examples=12, deadline=None)
@given(tilt_x=st.floats(-0.6, 0.6), tilt_y=st.floats(-0.6, 0.6), height=st.floats(0.03, 0.08),
       mode=st.sampled_from(["planar", "base-parallel"]))
def test_random_tilted_cuts_stay_inside_and_conserve_material(tilt_x: float, tilt_y: float, height: float,
                                                             mode: str) -> None:
    n = np.array([tilt_x, tilt_y, 1.0]) / np.linalg.norm([tilt_x, tilt_y, 1.0])
    solid = manifold3d.Manifold.cube((0.3, 0.24, 0.3), center=True).translate((0.0, 0.0, 0.15))
    kept = solid.trim_by_plane(tuple(n), float(n @ [0.0, 0.0, height]))
    data = kept.to_mesh()
    mesh = trimesh.Trimesh(np.asarray(data.vert_properties)[:, :3], np.asarray(data.tri_verts))
    chunk = Chunk(id=9, mesh=mesh, volume_m3=float(mesh.volume), order=0,
                  base_plane=Plane(tuple(n), (0.0, 0.0, height)))
    cfg = SlicerConfig(mode=mode)
    tp = slice_chunk(chunk, cfg)
    pts = _extrusion_points(tp)[::7]
    assert trimesh.proximity.signed_distance(mesh, pts).min() >= -cfg.bead_width / 2 - 1e-9
    assert tp.total_volume == pytest.approx(mesh.volume, rel=0.03)
