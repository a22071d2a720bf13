"""slicing stage: chunks become toolpaths (built-in planar, base-parallel or auto slicer, or CuraEngine) and G-code.

:func:`slice_chunk` slices one chunk, :func:`slice_plan` a whole plan into ``gcode/chunk_<id>.gcode``;
:func:`write_gcode` and :func:`read_gcode` convert between a :class:`Toolpath` and G-code (ours,
CuraEngine's, or any Marlin-style file).
"""

from .cura import cura_available, cura_settings, slice_chunk_cura
from .errors import CuraEngineError, GCodeError, SlicerError
from .gcode_reader import parse_gcode, read_gcode
from .gcode_writer import gcode_lines, write_gcode
from .layers import LayerFrame, LayerStack, layer_frame, layer_tops, slice_layers
from .plan_slicer import ChunkSlice, slice_plan, summarise
from .preview import preview_layers
from .slicer import slice_chunk, slice_chunk_builtin
from .toolpath import MoveType, Toolpath

__all__ = [
    "ChunkSlice",
    "CuraEngineError",
    "GCodeError",
    "LayerFrame",
    "LayerStack",
    "MoveType",
    "SlicerError",
    "Toolpath",
    "cura_available",
    "cura_settings",
    "gcode_lines",
    "layer_frame",
    "layer_tops",
    "parse_gcode",
    "preview_layers",
    "read_gcode",
    "slice_chunk",
    "slice_chunk_builtin",
    "slice_chunk_cura",
    "slice_layers",
    "slice_plan",
    "summarise",
    "write_gcode",
]
