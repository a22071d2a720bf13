import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.geometry.builtins import builtin_mesh
from aerial_print_env.geometry.meshes import to_manifold
from aerial_print_env.geometry.sweep import Sweep, volume_below

MESHES = {name: builtin_mesh(name) for name in ("box", "arch", "tower")}
SOLIDS = {name: to_manifold(m) for name, m in MESHES.items()}


def _manifold_below(solid, n, d):
    return solid.split_by_plane(tuple(map(float, n)), float(d))[1].volume()


@pytest.mark.parametrize("normal", [(0, 0, 1), (0.3, -0.2, 1.0), (1.0, 0.5, 1.0)])
def test_dome_sweep_equals_manifold_cuts(dome, normal):
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    proj = dome.vertices @ n
    offsets = np.linspace(proj.min(), proj.max(), 11)
    got = volume_below(dome.vertices, dome.faces, n, offsets)
    solid = to_manifold(dome)
    want = [_manifold_below(solid, n, d) for d in offsets]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-10 * dome.volume + 1e-15)
    assert got[0] == pytest.approx(0.0, abs=1e-15) and got[-1] == pytest.approx(dome.volume, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(
    name=st.sampled_from(sorted(MESHES)),
    polar=st.floats(0.0, 1.2),
    azimuth=st.floats(0.0, 2 * np.pi),
    frac=st.floats(0.0, 1.0),
)
def test_sweep_matches_cut_property(name, polar, azimuth, frac):
    mesh = MESHES[name]
    n = np.array([np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar)])
    proj = mesh.vertices @ n
    d = proj.min() + frac * (proj.max() - proj.min())
    got = volume_below(mesh.vertices, mesh.faces, n, [d])[0]
    want = _manifold_below(SOLIDS[name], n, d)
    assert got == pytest.approx(want, abs=1e-9 * mesh.volume)


def test_area_is_the_cross_section(dome):
    n = np.array([0.2, 0.1, 1.0])
    n /= np.linalg.norm(n)
    sweep = Sweep.prepare(dome.vertices, dome.faces, n[None])
    d = np.array([[0.05, 0.1, 0.2]])
    eps = 1e-6
    _, area = sweep.evaluate(d)
    vp, _ = sweep.evaluate(d + eps)
    vm, _ = sweep.evaluate(d - eps)
    np.testing.assert_allclose(area, (vp - vm) / (2 * eps), rtol=1e-5)


def test_counting_and_binary_search_paths_agree(dome):
    rng = np.random.default_rng(1)
    n = rng.normal(size=(7, 3))
    n[:, 2] = np.abs(n[:, 2]) + 1
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    sweep = Sweep.prepare(dome.vertices, dome.faces, n)
    lo, hi = sweep.height_range()
    offsets = np.linspace(lo, hi, 30).T  # binary-search path (more than 24 offsets)
    v_all, a_all = sweep.evaluate(offsets, local=True)
    v_few, a_few = sweep.evaluate(offsets[:, 3:6], local=True)  # counting path
    np.testing.assert_allclose(v_few, v_all[:, 3:6], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(a_few, a_all[:, 3:6], rtol=1e-10, atol=1e-15)
    assert sweep.volume == pytest.approx(dome.volume, rel=1e-12)


def test_unsorted_offsets_refused(dome):
    sweep = Sweep.prepare(dome.vertices, dome.faces, np.array([[0.0, 0.0, 1.0]]))
    with pytest.raises(ValueError, match="sorted"):
        sweep.evaluate(np.array([[0.2, 0.1, 0.3, 0.0, 0.1, 0.2, 0.3]]))
