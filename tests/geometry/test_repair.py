"""Closing small holes (``--repair``, ``mesh_repair``): the Stanford bunny that pymeshfix ships, and
procedural spheres with holes cut in their lower half."""

from __future__ import annotations

import importlib.resources
import importlib.util
import sys
import types

import numpy as np
import pytest
import trimesh

from aerial_print_env.config import Config, ConfigError, load_config
from aerial_print_env.geometry.meshes import MeshError, load_mesh, open_edge_count, validate_mesh
from aerial_print_env.geometry.repair import MAX_HOLE_SHARE, find_holes

needs_pymeshfix = pytest.mark.skipif(importlib.util.find_spec("pymeshfix") is None,
                                     reason="pymeshfix not installed (pip install -e '.[test]' installs it)")


def holed_sphere(big: bool = False) -> tuple[trimesh.Trimesh, trimesh.Trimesh]:
    """A closed icosphere (r = 0.1 m) with a flat base (its cap below z = -0.06 m pressed flat), standing
    on the ground, and a copy with holes cut in its base and its lower side.

    Small: three holes of different sizes (one face in the base's middle, a patch of ~10 faces at the
    base's rim, one of ~30 on the side), each under 3 % of the surface. Big: the side beyond x = 0.05 m
    removed, a hole of ~20 % of the surface.
    """
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.1)
    vertices = sphere.vertices.copy()
    vertices[:, 2] = np.maximum(vertices[:, 2], -0.06) + 0.06
    sphere = trimesh.Trimesh(vertices, sphere.faces, process=False)
    centres = sphere.triangles_center
    drop = np.zeros(len(sphere.faces), dtype=bool)
    if big:
        drop = centres[:, 0] > 0.05
    else:
        drop[np.argmin(np.linalg.norm(centres - (0.0, 0.0, 0.0), axis=1))] = True
        for centre, radius in (((0.07, 0.0, 0.0), 0.02), ((-0.05, -0.06, 0.03), 0.03)):
            drop |= np.linalg.norm(centres - np.asarray(centre), axis=1) < radius
    return sphere, trimesh.Trimesh(sphere.vertices, sphere.faces[~drop], process=False)


@needs_pymeshfix
def test_small_holes_are_closed_and_reported():
    sphere, holed = holed_sphere()
    assert [h.edges for h in sorted(find_holes(holed), key=lambda h: h.edges)] == [3, 12, 14]
    fixed = validate_mesh(holed, "holed", fill_holes=True)
    assert fixed.is_watertight and fixed.is_winding_consistent and open_edge_count(fixed) == 0
    assert fixed.volume == pytest.approx(sphere.volume, rel=5e-3)
    report = fixed.metadata["repair"]
    assert report.holes_filled == 3 and report.debris_components == 0
    assert report.faces_after > report.faces_before and report.vertices_after > report.vertices_before
    assert report.faces_after == len(fixed.faces) and report.vertices_after == len(fixed.vertices)
    assert report.volume_before_m3 == pytest.approx(sphere.volume, rel=5e-3)
    assert report.volume_after_m3 == pytest.approx(fixed.volume, rel=1e-9)
    assert report.vertex_shift_m == 0.0  # MeshFix keeps the original vertices where they are
    assert 0 < report.patch_reach_m < 0.03 and report.max_displacement_m == report.patch_reach_m
    text = report.summary()
    assert "filled 3 holes (14, 12, 3 boundary edges)" in text
    assert f"faces {report.faces_before} -> {report.faces_after}" in text and "volume" in text


def test_open_mesh_without_repair_is_refused_with_a_hint():
    _, holed = holed_sphere()
    with pytest.raises(MeshError, match=r"29 open or non-manifold edges.*--repair"):
        validate_mesh(holed, "holed")


def test_closed_mesh_is_not_touched():
    sphere, _ = holed_sphere()
    out = validate_mesh(sphere, fill_holes=True)
    assert "repair" not in out.metadata and len(out.faces) == len(sphere.faces)


@needs_pymeshfix
def test_big_hole_is_refused_unless_allowed():
    _, holed = holed_sphere(big=True)
    with pytest.raises(MeshError, match=r"not a closed volume: \d+ open edges in 1 hole; 1 too large"):
        validate_mesh(holed, "big", fill_holes=True)
    fixed = validate_mesh(holed, "big", fill_holes=True, max_hole_share=0.5)  # explicitly allowed: closed
    assert fixed.is_watertight and fixed.metadata["repair"].holes_filled == 1


@needs_pymeshfix
def test_stanford_bunny_is_repaired(tmp_path):
    """The scanned bunny that pymeshfix ships: five holes in its base and 66 loose triangles."""
    bunny = importlib.resources.files("pymeshfix") / "examples" / "StanfordBunny.ply"
    with pytest.raises(MeshError, match=r"485 open or non-manifold edges"):
        load_mesh(bunny, units="mm")
    fixed = load_mesh(bunny, units="mm", repair=True)
    report = fixed.metadata["repair"]
    assert fixed.is_watertight and report.holes_filled == 5
    assert report.debris_components == 66 and report.debris_faces == 66
    assert fixed.volume == pytest.approx(report.volume_before_m3, rel=5e-3)  # ~25 cm^3 either way
    assert report.vertex_shift_m == 0.0 and report.patch_reach_m < 5e-3


def test_missing_pymeshfix_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "pymeshfix", None)  # import fails as when it is not installed
    _, holed = holed_sphere()
    with pytest.raises(MeshError, match=r"needs the pymeshfix package: pip install pymeshfix"):
        validate_mesh(holed, fill_holes=True)


def test_result_still_open_is_refused(monkeypatch):
    """A filler that leaves the holes (stands in for a MeshFix failure): refused, naming the open edges."""

    class NoFill:
        def set_quiet(self, quiet):
            pass

        def load_array(self, v, f):
            self.arrays = (v, f)

        def fill_small_boundaries(self, nbe=0, refine=True):
            return 0

        def return_arrays(self):
            return self.arrays

    monkeypatch.setitem(sys.modules, "pymeshfix", types.SimpleNamespace(PyTMesh=NoFill))
    _, holed = holed_sphere()
    with pytest.raises(MeshError, match=r"still not a closed volume after hole filling \(3 holes found\): 29 open"):
        validate_mesh(holed, fill_holes=True)


def test_config_keys():
    assert Config().mesh_repair is False and Config().mesh_repair_max_hole == MAX_HOLE_SHARE
    assert load_config(None, {"mesh_repair": True}).mesh_repair is True
    with pytest.raises(ConfigError, match=r"'mesh_repair' must be true or false, got 'yes'"):
        load_config(None, {"mesh_repair": "yes"})
    with pytest.raises(ConfigError, match=r"'mesh_repair_max_hole' must be > 0"):
        load_config(None, {"mesh_repair_max_hole": 0})
