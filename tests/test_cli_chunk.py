import json

import numpy as np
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
