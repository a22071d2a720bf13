import importlib.util
import json

import numpy as np
import pytest
import trimesh

from aerial_print_env.cli.common import parse_fleet
from aerial_print_env.cli.main import main


def test_chunk_builtin_writes_plan_and_pictures(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["chunk", "--builtin", "box", "--fleet", "4x7", "--out", str(out), "--quiet"])
    assert rc == 0
    printed = capsys.readouterr().out
    assert "volume [L]" in printed and "UAV" in printed and "order" in printed
    data = json.loads((out / "plan.json").read_text())
    assert len(data["chunks"]) == 4
    for c in data["chunks"]:
        assert (out / c["stl"]).is_file()
    assert (out / "chunks.png").stat().st_size > 10000 and (out / "tree.png").is_file()
    from aerial_print_env.config import load_config

    made_with = load_config(out / "config.yaml")  # the settings the plan was made with, for simulate
    assert made_with.fleet.count == 4 and made_with.fleet.capacity_l == (7.0,)


def test_chunk_mesh_file_in_mm(tmp_path):
    mesh = trimesh.creation.box(extents=(300.0, 200.0, 100.0))
    mesh.apply_translation((0, 0, 50.0))
    path = tmp_path / "part.stl"
    mesh.export(path)
    out = tmp_path / "run"
    assert main(["chunk", "--mesh", str(path), "--units", "mm", "--fleet", "3x2.5", "--out", str(out),
                 "--quiet", "--no-pictures"]) == 0
    data = json.loads((out / "plan.json").read_text())
    assert np.isclose(sum(c["volume_m3"] for c in data["chunks"]), 0.006, rtol=1e-6)


def test_open_mesh_is_refused(tmp_path, capsys):
    mesh = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    mesh.update_faces(np.arange(10))
    path = tmp_path / "open.stl"
    mesh.export(path)
    rc = main(["chunk", "--mesh", str(path), "--fleet", "2x1", "--out", str(tmp_path / "o"), "--quiet"])
    assert rc == 2
    assert "open or non-manifold edges" in capsys.readouterr().err


def test_small_fleet_and_bad_fleet_string(tmp_path, capsys):
    assert main(["chunk", "--builtin", "dome", "--fleet", "2x4", "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "8 L" in err and "25.24 L" in err
    assert main(["chunk", "--builtin", "dome", "--fleet", "eight", "--out", str(tmp_path), "--quiet"]) == 2
    assert "NxL" in capsys.readouterr().err
    assert parse_fleet("8x4") == (8, 4.0) and parse_fleet("3X2.5") == (3, 2.5)


def test_config_file_and_unknown_key(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("mesh: box\nfleet:\n  count: 4\n  capacity_l: [7.0]\nsearch:\n  bogus: 1\n")
    assert main(["chunk", "--config", str(cfg), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "unknown config key 'search.bogus'" in capsys.readouterr().err


def _holed_sphere_file(tmp_path, big=False):
    from .geometry.test_repair import holed_sphere

    sphere, holed = holed_sphere(big=big)
    path = tmp_path / ("big_hole.stl" if big else "holes.stl")
    holed.export(path)
    return sphere, path


def test_open_mesh_refusal_names_count_and_repair(tmp_path, capsys):
    _, path = _holed_sphere_file(tmp_path)
    assert main(["chunk", "--mesh", str(path), "--fleet", "1x5", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "not a closed volume: 29 open or non-manifold edges" in err and "--repair" in err


@pytest.mark.skipif(importlib.util.find_spec("pymeshfix") is None, reason="pymeshfix not installed")
def test_chunk_repair_closes_small_holes(tmp_path, capsys):
    sphere, path = _holed_sphere_file(tmp_path)
    out = tmp_path / "run"
    assert main(["chunk", "--mesh", str(path), "--repair", "--fleet", "1x5", "--out", str(out), "--quiet",
                 "--no-pictures"]) == 0
    printed = capsys.readouterr().out
    assert "filled 3 holes" in printed and "faces 1233 -> " in printed and "max displacement" in printed
    data = json.loads((out / "plan.json").read_text())
    assert sum(c["volume_m3"] for c in data["chunks"]) == pytest.approx(sphere.volume, rel=5e-3)


@pytest.mark.skipif(importlib.util.find_spec("pymeshfix") is None, reason="pymeshfix not installed")
def test_config_mesh_repair_and_big_hole(tmp_path, capsys):
    _, small = _holed_sphere_file(tmp_path)
    _, big = _holed_sphere_file(tmp_path, big=True)
    cfg = tmp_path / "c.yaml"
    cfg.write_text(f"mesh: {small.name}\nmesh_repair: true\nfleet:\n  count: 1\n  capacity_l: [5.0]\n")
    assert main(["chunk", "--config", str(cfg), "--out", str(tmp_path / "a"), "--quiet", "--no-pictures"]) == 0
    assert "filled 3 holes" in capsys.readouterr().out
    rc = main(["chunk", "--mesh", str(big), "--repair", "--fleet", "1x5", "--out", str(tmp_path / "b"), "--quiet"])
    assert rc == 2
    err = capsys.readouterr().err
    assert err.startswith("aerial-print chunk: error: ") and "too large to close safely" in err
    assert "Traceback" not in err and not (tmp_path / "b" / "plan.json").exists()
