"""Structure families: seeded draws within their ranges, closed solids of the drawn size."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.config.env import STRUCTURE_FAMILIES
from aerial_print_env.geometry.families import FAMILIES, draw_params, family_mesh
from aerial_print_env.geometry.meshes import validate_mesh


def test_the_config_names_every_family() -> None:
    assert tuple(FAMILIES) == STRUCTURE_FAMILIES


@pytest.mark.parametrize("family", list(FAMILIES))
def test_same_generator_state_same_structure(family: str) -> None:
    a = draw_params(family, np.random.default_rng(7))
    b = draw_params(family, np.random.default_rng(7))
    c = draw_params(family, np.random.default_rng(8))
    assert a == b and a != c
    ma, mb = family_mesh(family, a), family_mesh(family, b)
    assert np.array_equal(ma.vertices, mb.vertices) and np.array_equal(ma.faces, mb.faces)


def _expected_extent(family: str, p: dict[str, float]) -> tuple[float, float]:
    """The solid's horizontal radius about z (m) and its height (m)."""
    if family == "dome":
        return p["radius"], p["radius"]
    if family == "wall":
        return math.hypot(p["length"], p["thickness"]) / 2, p["height"]
    return p["radius"], p["height"]


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), family=st.sampled_from(sorted(FAMILIES)))
def test_family_mesh_is_closed_and_within_its_ranges(seed: int, family: str) -> None:
    p = draw_params(family, np.random.default_rng(seed))
    for key, lo, hi in FAMILIES[family].ranges:
        assert lo <= p[key] <= hi, (key, p[key])
    mesh = family_mesh(family, p)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    validate_mesh(mesh)  # refuses an open or inside-out mesh
    (x0, y0, z0), (x1, y1, z1) = mesh.bounds
    radius, height = _expected_extent(family, p)
    assert z0 == pytest.approx(0.0, abs=1e-9) and z1 == pytest.approx(height, rel=1e-6)
    r = np.hypot(mesh.vertices[:, 0], mesh.vertices[:, 1]).max()
    assert r == pytest.approx(radius, rel=1e-6)
    assert 0.05e-3 < mesh.volume < 1.1e-3  # the documented 0.09-1.05 L, one tank of the default fleet


def test_out_of_range_or_missing_parameters_are_refused() -> None:
    p = draw_params("dome", np.random.default_rng(0))
    with pytest.raises(ValueError, match="radius = 0.5 is outside its range"):
        family_mesh("dome", {**p, "radius": 0.5})
    with pytest.raises(ValueError, match="takes the parameters"):
        family_mesh("tower", p)
    with pytest.raises(ValueError, match="unknown structure family 'igloo'"):
        draw_params("igloo", np.random.default_rng(0))
