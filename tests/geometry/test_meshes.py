import numpy as np
import pytest
import trimesh

from aerial_print_env.geometry.meshes import MeshError, load_mesh, validate_mesh


def _box():
    return trimesh.creation.box(extents=(0.2, 0.1, 0.05))


@pytest.mark.parametrize("ext", ["stl", "obj", "ply"])
def test_load_formats_in_mm(tmp_path, ext):
    m = _box()
    m.apply_scale(1000.0)
    path = tmp_path / f"box.{ext}"
    m.export(path)
    loaded = load_mesh(path, units="mm")
    assert loaded.is_watertight
    assert loaded.volume == pytest.approx(0.2 * 0.1 * 0.05, rel=1e-6)


def test_open_mesh_names_open_edges(tmp_path):
    m = _box()
    m.update_faces(np.arange(len(m.faces) - 1))
    path = tmp_path / "open.stl"
    m.export(path)
    with pytest.raises(MeshError, match=r"not a closed volume: \d+ open"):
        load_mesh(path)


def test_non_finite_vertex_refused():
    m = _box()
    v = m.vertices.copy()
    v[0, 0] = np.nan
    with pytest.raises(MeshError, match="non-finite"):
        validate_mesh(trimesh.Trimesh(v, m.faces, process=False))


def test_inverted_and_unmerged_mesh_is_repaired():
    m = _box()
    tris = m.triangles[:, ::-1]  # every face flipped, vertices not shared
    soup = trimesh.Trimesh(tris.reshape(-1, 3), np.arange(len(tris) * 3).reshape(-1, 3), process=False)
    fixed = validate_mesh(soup)
    assert fixed.is_watertight and fixed.is_winding_consistent
    assert fixed.volume == pytest.approx(0.2 * 0.1 * 0.05, rel=1e-9)


def test_inconsistent_single_face_flip_is_repaired():
    m = _box()
    faces = m.faces.copy()
    faces[3] = faces[3][::-1]
    fixed = validate_mesh(trimesh.Trimesh(m.vertices, faces, process=False))
    assert fixed.is_winding_consistent and fixed.volume > 0


def test_bad_units_and_format(tmp_path):
    with pytest.raises(MeshError, match="units"):
        load_mesh(tmp_path / "x.stl", units="in")
    with pytest.raises(MeshError, match="format"):
        load_mesh(tmp_path / "x.step")
