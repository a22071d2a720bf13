"""G-code writer: the dialect's header, layer and type comments, units, tool axis."""

from __future__ import annotations

import numpy as np
import pytest

from aerial_print_env.config.slicer import SlicerConfig
from aerial_print_env.slicing.gcode_writer import gcode_lines, write_gcode
from aerial_print_env.slicing.slicer import slice_chunk
from aerial_print_env.slicing.toolpath import MoveType, Toolpath


def _tiny() -> Toolpath:
    start = np.array([[0.0, 0.0, 0.006], [0.1, 0.0, 0.006], [0.1, 0.1, 0.006]])
    end = np.array([[0.1, 0.0, 0.006], [0.1, 0.1, 0.006], [0.1, 0.1, 0.012]])
    return Toolpath(start=start, end=end, volume=np.array([6e-6, 0.0, 0.0]), feed=np.array([0.05, 0.3, 0.3]),
                    layer=np.array([0, 1, 1]), kind=np.array([MoveType.WALL_OUTER, MoveType.TRAVEL, MoveType.TRAVEL]),
                    tool_axis=np.tile([0.0, 0.0, 1.0], (3, 1)))


def test_dialect_and_units() -> None:
    lines = gcode_lines(_tiny(), header={"chunk": 7})
    text = "\n".join(lines)
    for word in ("G90", "M83", "G21", "VOLUMETRIC", "; chunk: 7", ";LAYER_COUNT:2"):
        assert word in text
    moves = [ln for ln in lines if ln.startswith(("G0 ", "G1 "))]
    assert moves[0] == "G0 X0.000000 Y0.000000 Z6.000000"
    assert moves[1] == "G1 F3000.000000 X100.000000 Y0.000000 Z6.000000 E6000.000000"  # mm, mm/min, mm^3
    assert moves[2].startswith("G0 F18000.000000 X100.000000 Y100.000000")
    assert lines.index(";LAYER:0") < lines.index(";TYPE:WALL-OUTER") < lines.index(";LAYER:1")
    assert ";TYPE:TRAVEL" in lines
    assert not any(ln.startswith(";TOOL_AXIS") for ln in lines)


def test_base_parallel_writes_the_tool_axis_once(tilted_chunk) -> None:
    tp = slice_chunk(tilted_chunk, SlicerConfig(mode="base-parallel"))
    lines = gcode_lines(tp)
    axis = [ln for ln in lines if ln.startswith(";TOOL_AXIS:")]
    assert len(axis) == 1
    assert np.allclose([float(v) for v in axis[0][11:].split(",")], tp.tool_axis[0])


def test_write_makes_folders(tmp_path) -> None:
    out = write_gcode(_tiny(), tmp_path / "gcode" / "chunk_0.gcode")
    assert out.is_file() and out.read_text().endswith(";END\n")


def test_a_gap_becomes_a_positioning_move() -> None:
    tp = _tiny()
    gap = Toolpath(start=tp.start + [[0, 0, 0], [0.01, 0, 0], [0, 0, 0]], end=tp.end, volume=tp.volume,
                   feed=tp.feed, layer=tp.layer, kind=tp.kind, tool_axis=tp.tool_axis)
    moves = [ln for ln in gcode_lines(gap) if ln.startswith(("G0", "G1"))]
    assert len(moves) == 5
    with pytest.raises(ValueError):
        Toolpath(start=tp.start, end=tp.end[:2], volume=tp.volume, feed=tp.feed, layer=tp.layer,
                 kind=tp.kind, tool_axis=tp.tool_axis)
