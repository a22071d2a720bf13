"""Slicing a whole plan: one G-code file and one preview per chunk, a summary, and figures that add up."""

from __future__ import annotations

import json

import numpy as np
import pytest

from aerial_print_env.config.slicer import SlicerConfig
from aerial_print_env.slicing import read_gcode, slice_plan
from aerial_print_env.slicing.plan_slicer import summarise
from aerial_print_env.slicing.slicer import slice_chunk


@pytest.mark.parametrize("mode", ["planar", "base-parallel"])
def test_slice_plan_writes_gcode_previews_and_summary(tmp_path, small_plan, mode: str) -> None:
    cfg = SlicerConfig(mode=mode)
    written = slice_plan(small_plan, cfg, tmp_path, progress=False)
    assert sorted(written) == [0, 1]
    for cid, path in written.items():
        assert path == tmp_path / "gcode" / f"chunk_{cid}.gcode"
        assert (tmp_path / f"layers_{cid}.png").stat().st_size > 10_000
        tp = read_gcode(path)
        direct = slice_chunk(small_plan.chunk(cid), cfg)
        assert len(tp) == len(direct)
        assert tp.total_volume == pytest.approx(direct.total_volume, rel=1e-9)
        assert f"; chunk: {cid}" in path.read_text()[:2000]
    summary = json.loads((tmp_path / "gcode" / "summary.json").read_text())
    assert [r["chunk"] for r in summary["chunks"]] == [0, 1]
    assert summary["slicer"]["mode"] == mode
    for r, c in zip(summary["chunks"], small_plan.chunks):
        assert r["material_l"] == pytest.approx(c.mesh.volume * 1e3, rel=0.03)
    assert not list(tmp_path.rglob("*.tmp"))


def test_summary_figures(box_chunk) -> None:
    tp = slice_chunk(box_chunk, SlicerConfig(infill_density=0.0))
    s = summarise(box_chunk, tp)
    assert s.layers == 10 and s.infill_m == 0
    assert s.wall_m == pytest.approx(10 * (2 * (0.19 + 0.14) + 2 * (0.17 + 0.12)))
    assert s.print_time_s == pytest.approx(float(np.sum(tp.length / tp.feed)))
