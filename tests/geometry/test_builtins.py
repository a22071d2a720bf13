import numpy as np
import pytest

from aerial_print_env.geometry.builtins import BUILTINS, DOME_VOLUME_M3, builtin_mesh
from aerial_print_env.geometry.cut import cut_mesh
from aerial_print_env.geometry.plan import Plane


@pytest.mark.parametrize("name", sorted(BUILTINS))
def test_builtin_is_closed_and_on_ground(name):
    m = builtin_mesh(name)
    assert m.is_watertight and m.is_winding_consistent
    assert m.volume > 0
    assert m.bounds[0][2] == pytest.approx(0.0, abs=1e-12)


def test_dome_matches_paper():
    m = builtin_mesh("dome")
    assert m.volume == pytest.approx(DOME_VOLUME_M3, rel=5e-3)
    assert 7000 <= len(m.faces) <= 9000
    assert np.linalg.norm(m.vertices, axis=1).max() == pytest.approx(0.30, rel=1e-7)


def test_shelter_is_large():
    m = builtin_mesh("shelter")
    assert m.extents[0] == pytest.approx(3.0, rel=1e-3)
    assert 0.1 < m.volume < 1.0


def test_arch_cut_leaves_two_legs():
    res = cut_mesh(builtin_mesh("arch"), Plane((0.0, 0.0, 1.0), (0.0, 0.0, 0.1)))
    assert len(res.negative) == 2 and len(res.positive) == 1


def test_unknown_builtin():
    with pytest.raises(ValueError, match="unknown built-in mesh 'sphere'"):
        builtin_mesh("sphere")
