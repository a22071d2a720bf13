"""G-code reader: a small stateful parser from G-code text to a :class:`Toolpath`.

Understands what slicers write for Marlin-style firmware: ``G0``/``G1`` moves, ``G90``/``G91``
absolute/relative positions, ``M82``/``M83`` absolute/relative E, ``G92`` position resets (``G92 E0``),
``G20``/``G21`` units, ``G28`` homing (position unknown until every axis is set again), ``M200``
volumetric mode, line numbers and checksums, ``;`` and ``( )`` comments, and the comments
``;LAYER:n``, ``;TYPE:<kind>`` (CuraEngine's names) and ``;TOOL_AXIS:x,y,z`` (this package's).
Other commands (temperatures, fans, dwell) are skipped. A move that changes no X, Y or Z
(retract, prime) makes no segment. ``G0`` and ``G1`` without E are travel; a ``G1`` with E takes
the current ``;TYPE:``; moves before the first ``;LAYER:`` get layer -1. Positions map to the
world as ``metres(plate) + offset``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from .errors import GCodeError
from .toolpath import MoveType, Toolpath

TYPE_KINDS = {
    "TRAVEL": MoveType.TRAVEL,
    "WALL-OUTER": MoveType.WALL_OUTER,
    "WALL-INNER": MoveType.WALL_INNER,
    "FILL": MoveType.FILL,
    "SKIN": MoveType.SKIN,
    "SUPPORT": MoveType.SUPPORT,
    "SUPPORT-INTERFACE": MoveType.SUPPORT,
}
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_WORD = re.compile(rf"\s*([A-Za-z])\s*({_NUMBER})")
_LINE_NUMBER = re.compile(r"^\s*[Nn]\s*\d+\s*")
_CHECKSUM = re.compile(r"\*\s*\d+\s*$")
_PAREN = re.compile(r"\([^)]*\)")
_STRING_ARG = {"M117", "M118", "M23", "M28", "M30", "M32", "M928"}  # commands with a free-text argument


def _words(code: str, lineno: int) -> list[tuple[str, float]]:
    """The (letter, value) words of a comment-free line, or a GCodeError naming the line."""
    out: list[tuple[str, float]] = []
    pos = 0
    while pos < len(code):
        m = _WORD.match(code, pos)
        if m is None:
            rest = code[pos:].strip()
            if not rest:
                break
            raise GCodeError(f"cannot parse {rest!r} in {code.strip()!r} (expected words like X12.5)", lineno)
        out.append((m.group(1).upper(), float(m.group(2))))
        pos = m.end()
    return out


class _State:
    """The machine state that the parser tracks while it reads."""

    def __init__(self) -> None:
        self.pos = [math.nan, math.nan, math.nan]  # mm, plate frame (nan: unknown)
        self.e = 0.0
        self.abs_xyz = True
        self.e_relative = False
        self.unit = 1.0  # mm per file unit
        self.feed: float | None = None  # mm/min
        self.layer = -1  # moves before the first ;LAYER: comment (start code, purge lines)
        self.kind = MoveType.OTHER
        self.axis = np.array([0.0, 0.0, 1.0])
        self.volumetric_m200: bool | None = None


def _comment(text: str, state: _State, lineno: int) -> None:
    """Apply the comments the reader understands (layer, type, tool axis)."""
    text = text.strip()
    if text.startswith("LAYER:"):
        try:
            state.layer = int(text[6:].strip())
        except ValueError:
            raise GCodeError(f"malformed layer comment {';' + text!r} (expected ;LAYER:<integer>)", lineno) from None
    elif text.startswith("TYPE:"):
        state.kind = TYPE_KINDS.get(text[5:].strip().upper(), MoveType.OTHER)
    elif text.startswith("TOOL_AXIS:"):
        try:
            axis = np.array([float(v) for v in text[10:].split(",")])
        except ValueError:
            axis = np.zeros(0)
        norm = float(np.linalg.norm(axis)) if axis.shape == (3,) else 0.0
        if not (math.isfinite(norm) and norm > 0):
            raise GCodeError(f"malformed tool axis comment {';' + text!r} (expected ;TOOL_AXIS:x,y,z)", lineno)
        state.axis = axis if abs(norm - 1.0) < 1e-12 else axis / norm


def parse_gcode(lines: Iterable[str], *, filament_diameter: float | None = None,
                offset: Sequence[float] = (0.0, 0.0, 0.0), default_feed: float | None = None) -> Toolpath:
    """Parse G-code lines into a toolpath (world frame, SI units).

    ``filament_diameter`` (m): E is filament length, so material = E x pi d^2 / 4; ``None``: E is
    volumetric (mm^3), as this package and CuraEngine's volumetric flavour write it (an ``M200 D``
    in the file overrides either). ``offset`` (m) is added to every position: the world position of
    the build plate's origin. ``default_feed`` (m/s) is used until the first F word.
    """
    if filament_diameter is not None and not (math.isfinite(filament_diameter) and filament_diameter > 0):
        raise ValueError(f"filament_diameter must be a positive number of metres or None, got {filament_diameter!r}")
    off = np.asarray(offset, dtype=float)
    if off.shape != (3,) or not np.all(np.isfinite(off)):
        raise ValueError(f"offset must be three finite numbers (m), got {offset!r}")
    filament_area = math.pi * (filament_diameter * 1e3) ** 2 / 4 if filament_diameter else None
    st = _State()
    starts: list[list[float]] = []
    ends: list[list[float]] = []
    vols: list[float] = []
    feeds: list[float] = []
    layers: list[int] = []
    kinds: list[int] = []
    axes: list[np.ndarray] = []
    for lineno, raw in enumerate(lines, start=1):
        code, _, comment = raw.partition(";")
        if comment:
            _comment(comment, st, lineno)
        if "(" in code:
            code = _PAREN.sub("", code)
        if "*" in code:
            code = _CHECKSUM.sub("", code)
        if code[:1] in "Nn " and code:
            code = _LINE_NUMBER.sub("", code)
        if not code.strip():
            continue
        head = code.split(None, 1)[0].upper()
        if head in _STRING_ARG:
            continue
        words = _words(code, lineno)
        letter, number = words[0]
        if letter not in "GMT":
            raise GCodeError(f"line starts with {letter}{number:g}, not a G, M or T command: {code.strip()!r}", lineno)
        if letter == "T":
            continue
        if number != int(number):
            continue  # sub-codes such as G29.1 are not motion
        cmd = f"{letter}{int(number)}"
        args = dict(words[1:])
        if cmd in ("G0", "G1"):
            if "F" in args:
                if not args["F"] > 0:
                    raise GCodeError(f"feed rate F{args['F']:g} must be > 0", lineno)
                st.feed = args["F"] * st.unit
            new = list(st.pos)
            for i, axis in enumerate("XYZ"):
                if axis in args:
                    v = args[axis] * st.unit
                    new[i] = v if st.abs_xyz else new[i] + v
            de = 0.0
            if "E" in args:
                v = args["E"] * st.unit
                de = v if (st.e_relative or not st.abs_xyz) else v - st.e
                st.e = st.e + v if (st.e_relative or not st.abs_xyz) else v
            known = not (math.isnan(st.pos[0]) or math.isnan(st.pos[1]) or math.isnan(st.pos[2]))
            if known and new != st.pos and not any(math.isnan(v) for v in new):
                if st.feed is None:
                    if default_feed is None:
                        raise GCodeError("move before any F word: the feed rate is unknown (pass default_feed)", lineno)
                    st.feed = default_feed * 6e4
                volumetric = st.volumetric_m200 if st.volumetric_m200 is not None else filament_area is None
                starts.append(st.pos)
                ends.append(new)
                vols.append(max(de, 0.0) * (1.0 if volumetric else (filament_area or 1.0)))
                feeds.append(st.feed)
                layers.append(st.layer)
                kinds.append(MoveType.TRAVEL if (cmd == "G0" or "E" not in args) else st.kind)
                axes.append(st.axis)
            st.pos = new
        elif cmd in ("G2", "G3"):
            raise GCodeError(f"arc move {cmd} is not supported (slice without arc fitting)", lineno)
        elif cmd == "G90":
            st.abs_xyz = True
        elif cmd == "G91":
            st.abs_xyz = False
        elif cmd == "M82":
            st.e_relative = False
        elif cmd == "M83":
            st.e_relative = True
        elif cmd == "G20":
            st.unit = 25.4
        elif cmd == "G21":
            st.unit = 1.0
        elif cmd == "G92":
            if not args:
                st.pos = [0.0, 0.0, 0.0]
                st.e = 0.0
            st.pos = [args[a] * st.unit if a in args else st.pos[i] for i, a in enumerate("XYZ")]
            if "E" in args:
                st.e = args["E"] * st.unit
        elif cmd == "G28":
            homed = [a for a in "XYZ" if a in args] or list("XYZ")
            st.pos = [math.nan if a in homed else st.pos[i] for i, a in enumerate("XYZ")]
        elif cmd == "M200":
            if "D" in args:
                st.volumetric_m200 = args["D"] > 0
    n = len(starts)
    if n == 0:
        return Toolpath.empty()
    scale = 1e-3
    return Toolpath(
        start=np.array(starts) * scale + off,
        end=np.array(ends) * scale + off,
        volume=np.array(vols) * 1e-9,
        feed=np.array(feeds) / 6e4,
        layer=np.array(layers, dtype=int),
        kind=np.array(kinds, dtype=np.int8),
        tool_axis=np.array(axes),
    )


def read_gcode(path: str | Path, **kwargs: object) -> Toolpath:
    """Read a G-code file into a toolpath; keyword arguments as :func:`parse_gcode`."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"G-code file not found: {path}")
    with path.open() as fh:
        return parse_gcode(fh, **kwargs)  # type: ignore[arg-type]
