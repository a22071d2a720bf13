"""``aerial-print slice PLAN_DIR``: G-code and previews for every chunk of a saved plan; clear errors."""

from __future__ import annotations

from aerial_print_env.cli.main import main
from aerial_print_env.geometry.plan_io import save_plan
from aerial_print_env.slicing import read_gcode


def test_slice_command_writes_every_chunk(tmp_path, small_plan, capsys) -> None:
    save_plan(small_plan, tmp_path)
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text("slicer:\n  walls: 3\n  infill_density: 0.5\n")
    assert main(["slice", str(tmp_path), "--config", str(cfg), "--quiet", "--mode", "base-parallel"]) == 0
    out = capsys.readouterr().out
    assert "material [L]" in out and "wrote 2 G-code files" in out
    for cid in (0, 1):
        tp = read_gcode(tmp_path / "gcode" / f"chunk_{cid}.gcode")
        assert tp.total_volume > 0
        assert (tmp_path / f"layers_{cid}.png").is_file()
    assert "walls=3" in (tmp_path / "gcode" / "chunk_0.gcode").read_text()[:3000]


def test_slice_command_errors(tmp_path, capsys) -> None:
    assert main(["slice", str(tmp_path / "missing"), "--quiet"]) == 2
    assert "plan.json" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("slicer:\n  wals: 3\n")
    assert main(["slice", str(tmp_path), "--config", str(bad)]) == 2
    assert "slicer.wals" in capsys.readouterr().err
