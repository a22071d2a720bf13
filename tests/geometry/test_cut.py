import numpy as np
import pytest

from aerial_print_env.geometry.builtins import builtin_mesh
from aerial_print_env.geometry.cut import cut_mesh, cut_solid
from aerial_print_env.geometry.meshes import to_manifold
from aerial_print_env.geometry.plan import Plane


@pytest.mark.parametrize("name", ["dome", "arch", "tower"])
def test_cut_conserves_volume_and_closes_pieces(name):
    mesh = builtin_mesh(name)
    n = np.array([0.3, 0.2, 1.0]) / np.linalg.norm([0.3, 0.2, 1.0])
    d = float(np.median(mesh.vertices @ n))
    res = cut_solid(to_manifold(mesh), n, d)
    assert res.ok
    pieces = res.negative + res.positive
    assert sum(p.volume for p in pieces) == pytest.approx(mesh.volume, rel=1e-9)
    for p in pieces:
        m = p.mesh()
        assert m.is_watertight and m.volume == pytest.approx(p.volume, rel=1e-9)
    for p in res.negative:
        assert (p.mesh().vertices @ n).max() <= d + 1e-9
    for p in res.positive:
        assert (p.mesh().vertices @ n).min() >= d - 1e-9


def test_cut_area_of_a_box_slab():
    box = builtin_mesh("box")  # 0.40 x 0.30 x 0.20
    res = cut_mesh(box, Plane((0.0, 0.0, 1.0), (0.0, 0.0, 0.05)))
    assert res.cut_area == pytest.approx(0.40 * 0.30, rel=1e-9)


def test_slivers_are_counted_not_kept():
    box = builtin_mesh("box")
    res = cut_mesh(box, Plane((0.0, 0.0, 1.0), (0.0, 0.0, 1e-5)), min_piece_volume=1e-5)
    assert res.slivers == 1 and not res.ok and not res.negative


def test_plane_missing_the_mesh_leaves_one_side_empty():
    res = cut_mesh(builtin_mesh("box"), Plane((0.0, 0.0, 1.0), (0.0, 0.0, 1.0)))
    assert not res.ok and not res.positive and len(res.negative) == 1
