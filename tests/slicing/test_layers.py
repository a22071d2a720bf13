"""Layer stacking: counts, heights, the lowest point of a tilted base, the base-parallel frame, bad chunks."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.geometry.plan import Chunk, Plane
from aerial_print_env.slicing.errors import SlicerError
from aerial_print_env.slicing.layers import base_normal, layer_frame, layer_tops, slice_layers



@settings(max_examples=60, deadline=None)
@given(height=st.floats(0.001, 1.0), layer=st.floats(0.001, 0.02))
def test_layer_count_is_height_over_layer_height_rounded_up(height: float, layer: float) -> None:
    tops, thick = layer_tops(height, layer, layer)
    assert len(tops) == max(1, math.ceil(height / layer - 1e-6))
    assert tops[-1] == pytest.approx(height)
    assert np.all(thick > 0) and thick.sum() == pytest.approx(height)
    assert np.all(thick <= layer * (1 + 1e-9))


def test_first_layer_height_is_its_own() -> None:
    tops, thick = layer_tops(0.05, 0.006, 0.01)
    assert tops[0] == pytest.approx(0.01) and thick[1] == pytest.approx(0.006)
    assert len(tops) == 1 + math.ceil(0.04 / 0.006)


def test_box_layers_and_sections(box_chunk: Chunk) -> None:
    stack = slice_layers(box_chunk, "planar", 0.006, 0.006)
    assert len(stack) == 10
    for region in stack.regions:
        assert region.area == pytest.approx(0.20 * 0.15, rel=1e-9)


def test_planar_tilted_chunk_starts_at_its_lowest_point(tilted_chunk: Chunk) -> None:
    frame = layer_frame(tilted_chunk, "planar")
    zmin = tilted_chunk.mesh.vertices[:, 2].min()
    assert frame.origin[2] == pytest.approx(zmin)
    stack = slice_layers(tilted_chunk, "planar", 0.006, 0.006)
    height = np.ptp(tilted_chunk.mesh.vertices[:, 2])
    assert len(stack) == math.ceil(height / 0.006 - 1e-6)
    assert not stack.regions[0].is_empty and stack.regions[0].area < 0.3 * 0.2 / 4


def test_base_parallel_frame_follows_the_base(tilted_chunk: Chunk) -> None:
    frame = layer_frame(tilted_chunk, "base-parallel")
    assert np.allclose(frame.axis, tilted_chunk.base_plane.n)
    assert np.allclose(frame.rotation @ frame.rotation.T, np.eye(3))
    assert np.linalg.det(frame.rotation) == pytest.approx(1.0)
    local = frame.to_local(tilted_chunk.mesh.vertices)
    assert local[:, 2].min() == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(frame.to_world(local), tilted_chunk.mesh.vertices)
    # the base is a face of the chunk: the first section is (almost) the whole cut
    stack = slice_layers(tilted_chunk, "base-parallel", 0.006, 0.006)
    base_faces = np.abs(local[tilted_chunk.mesh.faces][:, :, 2]).max(axis=1) < 1e-6
    assert stack.regions[0].area == pytest.approx(tilted_chunk.mesh.area_faces[base_faces].sum(), rel=0.02)


def test_base_normal_points_into_the_chunk(tilted_chunk: Chunk) -> None:
    base = tilted_chunk.base_plane
    flipped = Chunk(id=5, mesh=tilted_chunk.mesh, volume_m3=tilted_chunk.volume_m3, order=0,
                    base_plane=Plane(tuple(-base.n), base.point))
    assert np.allclose(base_normal(flipped), tilted_chunk.base_plane.n)


def test_empty_chunk_is_a_clear_error(make_chunk) -> None:
    with pytest.raises(SlicerError, match="empty mesh"):
        slice_layers(make_chunk(trimesh.Trimesh()), "planar", 0.006, 0.006)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_flat_chunk_is_a_clear_error(make_chunk) -> None:
    verts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=float)
    faces = np.array([[0, 1, 2], [1, 3, 2], [0, 2, 1], [1, 2, 3]])
    with pytest.raises(SlicerError, match="degenerate"):
        slice_layers(make_chunk(trimesh.Trimesh(verts, faces, process=False)), "planar", 0.006, 0.006)


def test_open_chunk_is_a_clear_error(make_chunk, make_box) -> None:
    mesh = make_box()
    open_mesh = trimesh.Trimesh(mesh.vertices, mesh.faces[:-1])
    with pytest.raises(SlicerError, match="not closed"):
        slice_layers(make_chunk(open_mesh), "planar", 0.006, 0.006)


def test_unknown_mode_is_refused(box_chunk: Chunk) -> None:
    with pytest.raises(SlicerError, match="mode"):
        layer_frame(box_chunk, "spiral")


def test_island_inside_a_hole_is_its_own_polygon(make_chunk) -> None:
    import manifold3d

    from aerial_print_env.geometry.meshes import from_manifold

    cube = manifold3d.Manifold.cube
    solid = (cube((0.3, 0.3, 0.03), center=True) - cube((0.2, 0.2, 0.1), center=True)
             + cube((0.1, 0.1, 0.03), center=True)).translate((0.0, 0.0, 0.015))
    stack = slice_layers(make_chunk(from_manifold(solid)), "planar", 0.006, 0.006)
    for region in stack.regions:
        assert region.area == pytest.approx(0.3 ** 2 - 0.2 ** 2 + 0.1 ** 2, rel=1e-6)
        assert region.geom_type == "MultiPolygon" and len(region.geoms) == 2
