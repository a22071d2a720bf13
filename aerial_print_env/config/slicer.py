"""Settings of the slicer (layers, walls, infill, speeds) and its backend."""

from __future__ import annotations

from dataclasses import dataclass

from .schema import bounded, choice, validate


@dataclass(frozen=True)
class SlicerConfig:
    """How a chunk becomes a toolpath.

    ``mode`` planar: horizontal layers from the chunk's lowest point; base-parallel: layers
    parallel to the chunk's base plane, the tool axis along its normal; auto: per chunk, the
    build direction with the least unsupported overhang, then the least staircase error, among
    vertical, the base normal and ``auto_cone_directions`` x ``auto_cone_rings`` directions on
    cones around vertical up to the arm's tilt limit (see :mod:`aerial_print_env.geometry.overhang`);
    the layers are planes normal to it and the tool axis is along it. ``backend`` cura runs
    ``cura_engine`` with the printer definitions in the folder ``cura_definitions`` (planar only).
    ``overhang_limit_deg`` is the largest angle from the build direction a downward-facing wall
    may lean out by and still print without support (45 degrees, the paper's phi_conn rule).
    """

    mode: str = choice("planar", ("planar", "base-parallel", "auto"))
    backend: str = choice("builtin", ("builtin", "cura"))
    cura_definitions: str = ""
    cura_engine: str = "CuraEngine"
    layer_height: float = bounded(0.006, lo=0.0, lo_open=True, doc="m")
    first_layer_height: float = bounded(0.006, lo=0.0, lo_open=True, doc="m")
    bead_width: float = bounded(0.010, lo=0.0, lo_open=True, doc="line width, m")
    walls: int = bounded(2, lo=0, hi=50)
    wall_order: str = choice("outer-first", ("outer-first", "inner-first"),
                             doc="outer wall before the inner ones (keeps the shape of a soft material) or after")
    infill_density: float = bounded(1.0, lo=0.0, hi=1.0)
    infill_pattern: str = choice("lines", ("lines", "grid"))
    infill_angle_deg: float = bounded(45.0, lo=-360.0, hi=360.0)
    print_speed: float = bounded(0.1, lo=0.0, lo_open=True, doc="m/s")
    first_layer_speed: float = bounded(0.05, lo=0.0, lo_open=True, doc="m/s")
    travel_speed: float = bounded(0.3, lo=0.0, lo_open=True, doc="m/s")
    overhang_limit_deg: float = bounded(45.0, lo=0.0, hi=90.0, lo_open=True, hi_open=True,
                                        doc="overhang limit: a face whose outward normal is within 90 deg minus"
                                            " this of the down direction -d overhangs, degrees")
    auto_cone_directions: int = bounded(8, lo=0, hi=360, doc="auto mode: azimuths sampled per cone (0: no cone)")
    auto_cone_rings: int = bounded(2, lo=1, hi=20,
                                   doc="auto mode: cones at tilts k / rings x the tilt limit, k = 1..rings")
    auto_max_tilt_deg: float = bounded(0.0, lo=0.0, hi=90.0, hi_open=True,
                                       doc="auto mode: largest tilt of the build direction from vertical,"
                                           " degrees; 0: the plan's phi_max (the fleet's extruder limit"
                                           " phi_extr and the connectivity limit, as for base-parallel layers)")

    def __post_init__(self) -> None:
        validate(self, "slicer.")
