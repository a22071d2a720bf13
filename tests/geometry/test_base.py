"""A part's base cut flat (``--base-cut``, ``mesh_base_cut``): a sphere, which touches the ground at
a point, and the Stanford bunny, whose scanned base is rounded."""

from __future__ import annotations

import importlib.resources
import importlib.util
import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.geometry.base import flatten_base
from aerial_print_env.geometry.meshes import MeshError, load_mesh
from aerial_print_env.planning.dependencies import ground_contact_area


def sphere(radius: float = 0.1) -> trimesh.Trimesh:
    m = trimesh.creation.icosphere(subdivisions=4, radius=radius)
    m.apply_translation([0.0, 0.0, radius])  # on the ground at one point
    return m


@settings(max_examples=12, deadline=None)
@given(depth=st.floats(0.005, 0.15))
def test_the_cut_removes_the_cap_below_it_and_lowers_the_rest(depth) -> None:
    m = sphere()
    out = flatten_base(m, depth)
    cut = out.metadata["base_cut"]
    z = np.asarray(out.vertices)[:, 2]
    assert out.is_watertight and out.is_winding_consistent
    assert z.min() == pytest.approx(0.0, abs=1e-12)  # lowered onto its new base, where the old lowest point was
    assert z.max() == pytest.approx(m.vertices[:, 2].max() - depth, abs=1e-12)
    # volume conserved: what is left plus what was removed is the original (exactly, by construction) ...
    assert out.volume + cut.removed_m3 == pytest.approx(m.volume, rel=1e-9)
    # ... and what was removed is the polyhedron's cap: the sphere's cap pi h^2 (3r - h) / 3 to mesh accuracy
    r, h = 0.1, depth
    assert cut.removed_m3 == pytest.approx(math.pi * h * h * (3 * r - h) / 3, rel=0.05, abs=2e-7)
    # the flat base is the cap's disc, and it is what the planner's ground check measures
    assert cut.base_area_m2 == pytest.approx(math.pi * (2 * r * h - h * h), rel=0.05, abs=3e-5)
    assert ground_contact_area(out, 0.0, 1e-6) == pytest.approx(cut.base_area_m2, rel=1e-6)


def test_a_sphere_has_no_base_until_cut() -> None:
    assert ground_contact_area(sphere(), 0.0, 1e-6) < 1e-6
    assert ground_contact_area(flatten_base(sphere(), 0.01), 0.0, 1e-6) > 5e-3


@pytest.mark.parametrize("depth, match", [(0.0, "positive number"), (float("nan"), "positive number"),
                                          (-0.01, "positive number"),
                                          (0.2, r"200 mm deep leaves nothing of a part 200 mm tall")])
def test_bad_depths_are_refused_with_their_values(depth, match) -> None:
    with pytest.raises(MeshError, match=match):
        flatten_base(sphere(), depth)


@pytest.mark.skipif(importlib.util.find_spec("pymeshfix") is None, reason="pymeshfix not installed")
def test_the_repaired_bunny_stands_on_its_cut_base() -> None:
    bunny = importlib.resources.files("pymeshfix") / "examples" / "StanfordBunny.ply"
    rounded = load_mesh(bunny, units="mm", repair=True)
    low = float(rounded.vertices[:, 2].min())
    assert ground_contact_area(rounded, low, 1e-6) < 1e-6  # why plan refused it
    flat = load_mesh(bunny, units="mm", repair=True, base_cut=0.002)
    cut = flat.metadata["base_cut"]
    assert "repair" in flat.metadata and flat.is_watertight
    assert ground_contact_area(flat, low, 1e-6) == pytest.approx(cut.base_area_m2, rel=1e-6)
    assert cut.base_area_m2 > 5e-4
    assert 0 < cut.removed_m3 < 0.05 * cut.volume_before_m3
    assert "removed" in cut.summary() and "cm^2" in cut.summary()
