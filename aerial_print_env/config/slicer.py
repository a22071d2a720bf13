"""Settings of the slicer (layers, walls, infill, speeds) and its backend."""

from __future__ import annotations

from dataclasses import dataclass

from .schema import bounded, choice, validate


@dataclass(frozen=True)
class SlicerConfig:
    """How a chunk becomes a toolpath.

    ``mode`` planar: horizontal layers from the chunk's lowest point; base-parallel: layers
    parallel to the chunk's base plane, the tool axis along its normal. ``backend`` cura runs
    ``cura_engine`` with the printer definitions in the folder ``cura_definitions`` (planar only).
    """

    mode: str = choice("planar", ("planar", "base-parallel"))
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

    def __post_init__(self) -> None:
        validate(self, "slicer.")
