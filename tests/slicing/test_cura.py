"""CuraEngine backend: settings derived from the config, clear errors, and (where installed) agreement."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from aerial_print_env.config.slicer import SlicerConfig
from aerial_print_env.slicing.cura import cura_available, cura_settings, slice_chunk_cura
from aerial_print_env.slicing.errors import CuraEngineError
from aerial_print_env.slicing.slicer import slice_chunk
from aerial_print_env.slicing.toolpath import MoveType

_CANDIDATES = [os.environ.get("AERIAL_PRINT_CURA_DEFINITIONS", ""), "/usr/share/cura/resources/definitions",
               "/opt/cura/definitions"]
DEFS = next((d for d in _CANDIDATES if d and (Path(d) / "fdmprinter.def.json").is_file()), "")
CURA = SlicerConfig(backend="cura", cura_definitions=DEFS)
needs_cura = pytest.mark.skipif(not cura_available(CURA), reason="CuraEngine or its definitions not installed")


def test_settings_follow_the_config() -> None:
    cfg = SlicerConfig(bead_width=0.008, infill_density=0.4, walls=3, print_speed=0.12, layer_height=0.005)
    s = cura_settings(cfg, np.array([100.0, 200.0, 50.0]))
    for key in ("line_width", "wall_line_width_0", "wall_line_width_x", "infill_line_width", "skin_line_width"):
        assert float(s[key]) == pytest.approx(8.0)
    assert float(s["infill_line_distance"]) == pytest.approx(20.0)
    assert float(s["infill_sparse_density"]) == pytest.approx(40.0)
    assert s["wall_line_count"] == "3" and s["top_layers"] == "0" and s["adhesion_type"] == "none"
    assert float(s["speed_wall_0"]) == pytest.approx(120.0) and float(s["layer_height"]) == pytest.approx(5.0)
    assert s["infill_angles"] == "[45.0, 135.0]"
    grid = cura_settings(replace(cfg, infill_pattern="grid"), np.ones(3))
    assert float(grid["infill_line_distance"]) == pytest.approx(40.0) and grid["infill_angles"] == "[45.0]"
    assert float(s["machine_width"]) > 200 and float(s["machine_depth"]) > 400


def test_missing_engine_says_what_to_install(tmp_path, box_chunk) -> None:
    (tmp_path / "fdmprinter.def.json").write_text("{}")
    cfg = SlicerConfig(backend="cura", cura_definitions=str(tmp_path), cura_engine="no-such-CuraEngine")
    with pytest.raises(CuraEngineError, match="apt-get install cura-engine"):
        slice_chunk(box_chunk, cfg)
    assert not cura_available(cfg)


def test_missing_definitions_say_what_to_install(tmp_path, box_chunk) -> None:
    with pytest.raises(CuraEngineError, match="cura_definitions is not set"):
        slice_chunk_cura(box_chunk, SlicerConfig(backend="cura"))
    with pytest.raises(CuraEngineError, match="no fdmprinter.def.json"):
        slice_chunk_cura(box_chunk, SlicerConfig(backend="cura", cura_definitions=str(tmp_path)))


def test_cura_slices_planar_only(tilted_chunk) -> None:
    with pytest.raises(CuraEngineError, match="planar"):
        slice_chunk_cura(tilted_chunk, replace(CURA, mode="base-parallel"))


@needs_cura
@pytest.mark.parametrize("name", ["box_chunk", "cylinder_chunk", "tilted_chunk", "ring_chunk"])
def test_cura_agrees_with_the_builtin_slicer(name: str, request) -> None:
    chunk = request.getfixturevalue(name)
    ours = slice_chunk(chunk, replace(CURA, backend="builtin"))
    cura = slice_chunk(chunk, CURA)

    def walls(tp, layers: int) -> float:
        on = np.isin(tp.kind, (MoveType.WALL_OUTER, MoveType.WALL_INNER)) & (tp.layer < layers)
        return float(tp.length[on].sum())

    # CuraEngine drops a last partial layer whose mid-plane is above the top; ours cuts it thinner
    assert ours.n_layers - 1 <= cura.n_layers <= ours.n_layers
    common = cura.n_layers
    assert walls(cura, common) == pytest.approx(walls(ours, common), rel=0.02)
    assert cura.total_volume == pytest.approx(chunk.mesh.volume, rel=0.03)
    assert cura.start[cura.extruding][:, 2].min() == pytest.approx(ours.start[ours.extruding][:, 2].min(), abs=1e-6)
