"""G-code reader: exact round trip of our own files, CuraEngine's Marlin output, parser state, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aerial_print_env.config.slicer import SlicerConfig
from aerial_print_env.slicing.errors import GCodeError
from aerial_print_env.slicing.gcode_reader import parse_gcode, read_gcode
from aerial_print_env.slicing.gcode_writer import gcode_lines, write_gcode
from aerial_print_env.slicing.slicer import slice_chunk
from aerial_print_env.slicing.toolpath import MoveType

FIELDS = ("start", "end", "volume", "feed", "layer", "kind", "tool_axis")

CURA_SNIPPET = """\
;FLAVOR:Marlin
;TIME:1234
;Filament used: 0.0123m
;Layer height: 0.2
;Generated with Cura_SteamEngine 4.13.0
M140 S60
M190 S60
M104 S200
M109 S200
M82 ;absolute extrusion mode
G28 ;Home
G92 E0 ;Reset Extruder
G1 Z2.0 F3000 ;Move Z Axis up
G1 X10.1 Y20 Z0.28 F5000.0 ;Move to start position
G1 X10.1 Y200.0 Z0.28 F1500.0 E15 ;Draw the first line
G92 E0
G1 F2700 E-5
;LAYER_COUNT:2
;LAYER:0
M107
G0 F6000 X100 Y100 Z0.2
;TYPE:WALL-OUTER
G1 F2700 E0
G1 F1200 X120 Y100 E0.66519
G1 X120 Y120 E1.33038
;TYPE:FILL
G0 F6000 X110 Y110
G1 F1800 X115 Y110 E1.49668
;MESH:NONMESH
;TIME_ELAPSED:10.5
;LAYER:1
G92 E0
G0 F6000 X100 Y100 Z0.4
;TYPE:WALL-INNER
G1 F1200 X100 Y120 E0.66519 ; inner wall
G1 F2700 E-6.5
M140 S0
M84
"""


def test_own_output_reads_back_exactly(tmp_path, ring_chunk, tilted_chunk) -> None:
    for chunk, mode in ((ring_chunk, "planar"), (tilted_chunk, "base-parallel")):
        tp = slice_chunk(chunk, SlicerConfig(mode=mode, infill_density=0.6))
        back = read_gcode(write_gcode(tp, tmp_path / f"c{chunk.id}.gcode"))
        assert len(back) == len(tp)
        for f in ("layer", "kind"):
            assert np.array_equal(getattr(back, f), getattr(tp, f)), f
        # six decimals of mm, mm^3 and mm/min: equal to the written precision
        assert np.allclose(back.start, tp.start, rtol=0, atol=5.1e-10)
        assert np.allclose(back.end, tp.end, rtol=0, atol=5.1e-10)
        assert np.allclose(back.volume, tp.volume, rtol=0, atol=5.1e-16)
        assert np.allclose(back.feed, tp.feed, rtol=0, atol=1e-11)
        assert np.array_equal(back.tool_axis, tp.tool_axis)


def test_cura_marlin_output_with_filament_and_offset() -> None:
    d = 1.75e-3
    area = math.pi * 1.75 ** 2 / 4  # mm^2
    offset = (-0.11, -0.11, 0.05)
    tp = parse_gcode(CURA_SNIPPET.splitlines(), filament_diameter=d, offset=offset)
    assert list(tp.layer) == [-1, 0, 0, 0, 0, 0, 1, 1]
    assert list(tp.kind) == [MoveType.OTHER, MoveType.TRAVEL, MoveType.WALL_OUTER, MoveType.WALL_OUTER,
                             MoveType.TRAVEL, MoveType.FILL, MoveType.TRAVEL, MoveType.WALL_INNER]
    # purge line: 15 mm of filament after G92 E0
    assert tp.volume[0] == pytest.approx(15 * area * 1e-9)
    # the retraction (E-5) and its prime (E0) make no segment and no material
    assert tp.volume[2] == pytest.approx(0.66519 * area * 1e-9)
    assert tp.volume[3] == pytest.approx(0.66519 * area * 1e-9)
    assert tp.volume[5] == pytest.approx((1.49668 - 1.33038) * area * 1e-9)
    # G92 E0 at layer 1: the absolute E restarts
    assert tp.volume[7] == pytest.approx(0.66519 * area * 1e-9)
    assert np.allclose(tp.start[2], np.array([0.100, 0.100, 0.0002]) + offset)
    assert np.allclose(tp.end[2], np.array([0.120, 0.100, 0.0002]) + offset)
    assert tp.feed[2] == pytest.approx(1200 / 60000) and tp.feed[1] == pytest.approx(0.1)
    assert tp.volume[tp.kind == MoveType.TRAVEL].sum() == 0


def test_volumetric_and_relative_modes() -> None:
    text = ["G21", "G90", "M83", "G92 X0 Y0 Z0", "G1 F600 X10 E5", "G91", "G1 X10 Y5 E2.5",
            "G90", "M82", "G92 E100", "G1 X30 Y5 E110", "G20", "G1 X2 Y0 Z0"]
    tp = parse_gcode(text)
    assert np.allclose(tp.volume, [5e-9, 2.5e-9, 10e-9, 0.0])
    assert np.allclose(tp.end[:3], [[0.01, 0, 0], [0.02, 0.005, 0], [0.03, 0.005, 0]])
    assert np.allclose(tp.end[3], [2 * 0.0254, 0, 0])


def test_m200_switches_to_volumetric() -> None:
    tp = parse_gcode(["M200 D1.75", "M83", "G92 X0 Y0 Z0", "G1 F600 X10 E7"], filament_diameter=1.75e-3)
    assert tp.volume[0] == pytest.approx(7e-9)


def test_line_numbers_checksums_and_comments() -> None:
    tp = parse_gcode(["N1 G92 X0 Y0 Z0*12", "N2 G1 F600 (paren comment) X1 E1 ; tail*9", "M117 Printing 50%"])
    assert len(tp) == 1 and tp.end[0, 0] == pytest.approx(0.001)


@pytest.mark.parametrize("line, where", [("G1 X1O Y2", "X1O"), ("G1 X", "X"), ("hello", "hello"),
                                         ("X10 Y2", "X10")])
def test_malformed_line_names_its_number(line: str, where: str) -> None:
    text = ["G21", "G90", line, "G1 X1"]
    with pytest.raises(GCodeError, match="line 3") as err:
        parse_gcode(text)
    assert err.value.line_number == 3 and isinstance(err.value, ValueError)


def test_malformed_comments_and_unsupported_moves_name_their_line() -> None:
    with pytest.raises(GCodeError, match="line 2: malformed layer"):
        parse_gcode(["G90", ";LAYER:x"])
    with pytest.raises(GCodeError, match="line 1: malformed tool axis"):
        parse_gcode([";TOOL_AXIS:0,0"])
    with pytest.raises(GCodeError, match="line 2: arc"):
        parse_gcode(["G90", "G2 X1 Y1 I1 J0"])
    with pytest.raises(GCodeError, match="line 2: move before any F"):
        parse_gcode(["G92 X0 Y0 Z0", "G1 X1"])
    assert len(parse_gcode(["G92 X0 Y0 Z0", "G1 X1"], default_feed=0.01)) == 1


def test_gcode_of_own_lines_parses_without_file(ring_chunk) -> None:
    tp = slice_chunk(ring_chunk, SlicerConfig())
    assert len(parse_gcode(gcode_lines(tp))) == len(tp)


def test_bad_reader_arguments(tmp_path) -> None:
    with pytest.raises(ValueError, match="filament_diameter"):
        parse_gcode([], filament_diameter=-1.0)
    with pytest.raises(ValueError, match="offset"):
        parse_gcode([], offset=(0, 0))
    with pytest.raises(FileNotFoundError):
        read_gcode(tmp_path / "missing.gcode")
