"""G-code writer: a toolpath as Marlin-style G-code with volumetric, relative extrusion.

Dialect (what the header of every file states): ``G21`` mm, ``G90`` absolute X Y Z in the world
frame, ``M83`` relative E, and E in mm^3 of material laid by that move (volumetric extrusion, as
Marlin's ``M200`` mode or CuraEngine's "RepRap (Volumetric)" flavour), F in mm/min. Travel is
``G0``, extrusion ``G1``; ``;LAYER:n`` and ``;TYPE:...`` comments as CuraEngine writes them. The
nozzle's tool axis (a unit vector, nozzle tip up the extruder) is a modal comment
``;TOOL_AXIS:x,y,z`` written before the first move whose axis differs from (0, 0, 1) or from the
previous one: firmware and viewers skip comments, the package's reader applies it to every move
that follows.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable, Mapping

import numpy as np

from .toolpath import MoveType, Toolpath

TYPE_NAMES = {
    MoveType.TRAVEL: "TRAVEL",
    MoveType.WALL_OUTER: "WALL-OUTER",
    MoveType.WALL_INNER: "WALL-INNER",
    MoveType.FILL: "FILL",
    MoveType.SKIN: "SKIN",
    MoveType.SUPPORT: "SUPPORT",
    MoveType.OTHER: "OTHER",
}
VERTICAL = np.array([0.0, 0.0, 1.0])

DIALECT = (
    "; dialect: G21 millimetres, G90 absolute X Y Z in the world frame, M83 relative extrusion",
    "; E is VOLUMETRIC: mm^3 of material deposited by each move (not filament length)",
    "; F in mm/min; G0 travel, G1 extrusion; ;LAYER:n and ;TYPE:<kind> as CuraEngine writes them",
    "; ;TOOL_AXIS:x,y,z (modal) = unit vector from the nozzle tip up the extruder; default 0,0,1",
)


def _header_lines(header: Mapping[str, object] | Iterable[str]) -> list[str]:
    if isinstance(header, Mapping):
        items = [f"{k}: {v}" for k, v in header.items()]
    else:
        items = [str(h) for h in header]
    return ["; " + line.replace("\n", " ") for line in items]


def gcode_lines(toolpath: Toolpath, *, header: Mapping[str, object] | Iterable[str] = (),
                decimals: int = 6) -> list[str]:
    """The G-code of ``toolpath`` as lines (see the module docstring for the dialect)."""
    tp = toolpath
    start_mm, end_mm = tp.start * 1e3, tp.end * 1e3
    vol_mm3 = tp.volume * 1e9
    feed_mm_min = tp.feed * 6e4
    n_layers = int(tp.layer.max()) + 1 if len(tp) else 0
    out = [";FLAVOR:Marlin", *DIALECT, *_header_lines(header),
           f";LAYER_COUNT:{n_layers}", "G21", "G90", "M83"]
    n = len(tp)
    if n == 0:
        return out + [";END"]
    axis_change = np.r_[np.any(tp.tool_axis[0] != VERTICAL),
                        np.any(tp.tool_axis[1:] != tp.tool_axis[:-1], axis=1)].tolist()
    gap = np.r_[True, np.any(tp.start[1:] != tp.end[:-1], axis=1)].tolist()
    feed_change = np.r_[True, tp.feed[1:] != tp.feed[:-1]].tolist()
    layers, kinds = tp.layer.tolist(), tp.kind.tolist()
    write_e = ((tp.kind != MoveType.TRAVEL) | (tp.volume > 0)).tolist()
    d = decimals
    xyz = ["X%.*f Y%.*f Z%.*f" % (d, x, d, y, d, z) for x, y, z in end_mm.tolist()]
    e_words = [" E%.*f" % (d, v) for v in vol_mm3.tolist()]
    f_words = ["F%.*f " % (d, f) for f in feed_mm_min.tolist()]
    layer: int | None = None
    kind: int | None = None
    for i in range(n):
        if layers[i] != layer:
            layer = layers[i]
            out.append(f";LAYER:{layer}")
        if axis_change[i]:
            out.append(";TOOL_AXIS:" + ",".join(repr(a) for a in tp.tool_axis[i].tolist()))
        if gap[i]:
            out.append("G0 X%.*f Y%.*f Z%.*f" % (d, start_mm[i, 0], d, start_mm[i, 1], d, start_mm[i, 2]))
        if kinds[i] != kind:
            kind = kinds[i]
            out.append(f";TYPE:{TYPE_NAMES[MoveType(kind)]}")
        out.append(("G0 " if kind == MoveType.TRAVEL else "G1 ") + (f_words[i] if feed_change[i] else "")
                   + xyz[i] + (e_words[i] if write_e[i] else ""))
    out.append(";END")
    return out


def write_gcode(toolpath: Toolpath, path: str | Path, *, header: Mapping[str, object] | Iterable[str] = (),
                decimals: int = 6) -> Path:
    """Write ``toolpath`` as G-code to ``path`` (parent folders made); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")  # a file is either whole or absent, also on Ctrl-C
    tmp.write_text("\n".join(gcode_lines(toolpath, header=header, decimals=decimals)) + "\n")
    tmp.replace(path)
    return path
