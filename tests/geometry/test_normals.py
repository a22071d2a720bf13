import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aerial_print_env.config import ExtruderConfig, SearchConfig
from aerial_print_env.geometry.normals import plane_offsets, sample_normals


@given(m=st.integers(1, 300), phi=st.floats(0.01, 1.5))
def test_normals_are_unit_within_phi_max_and_include_vertical(m, phi):
    n = sample_normals(m, phi)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=1e-12)
    assert np.arccos(np.clip(n[:, 2], -1, 1)).max() <= phi + 1e-12
    assert np.any(np.all(np.isclose(n, [0.0, 0.0, 1.0]), axis=1))
    assert abs(len(n) - m) <= max(3, 0.25 * m)


def test_full_azimuth_and_polar_range():
    n = sample_normals(61, math.radians(45))
    polar = np.degrees(np.arccos(n[:, 2]))
    assert polar.max() == pytest.approx(45.0)
    ring = n[np.isclose(polar, 45.0)]
    az = np.sort(np.arctan2(ring[:, 1], ring[:, 0]))
    assert np.diff(np.r_[az, az[0] + 2 * np.pi]).max() < np.radians(30)


def test_phi_max_is_the_smaller_limit():
    cfg = SearchConfig(phi_conn_deg=45.0)
    steep = ExtruderConfig(nozzle_height=0.01, head_half_length=0.03)  # arctan(1/3) = 18.4 deg
    assert cfg.phi_max(steep.phi_extr) == pytest.approx(math.atan(1 / 3))
    assert cfg.phi_max(ExtruderConfig().phi_extr) == pytest.approx(math.radians(45.0))


def test_plane_offsets_dedupe_drop_extremes_and_thin():
    verts = np.array([[0, 0, z] for z in (0.0, 0.0, 0.1, 0.1 + 1e-7, 0.2, 0.3, 0.4, 0.5, 0.5)], float)
    off = plane_offsets(verts, np.array([0.0, 0.0, 1.0]), count=10, tol=1e-6)
    np.testing.assert_allclose(off, [0.1, 0.2, 0.3, 0.4])
    thin = plane_offsets(verts, np.array([0.0, 0.0, 1.0]), count=2, tol=1e-6)
    assert len(thin) == 2 and thin[0] == pytest.approx(0.1) and thin[-1] == pytest.approx(0.4)


def test_bad_arguments():
    with pytest.raises(ValueError, match="phi_max"):
        sample_normals(10, 2.0)
    with pytest.raises(ValueError, match=">= 1"):
        sample_normals(0, 0.5)
