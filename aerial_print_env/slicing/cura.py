"""Optional CuraEngine backend: slice a planar chunk with ``CuraEngine`` and read its G-code back.

CuraEngine's command line does not evaluate the setting formulas of its definition files: a setting
that is not given takes its ``default_value``, whatever its parents say. So this module passes every
setting of ``fdmprinter.def.json`` explicitly with ``-s``: the defaults, overridden by the values
derived from :class:`SlicerConfig` (every line width, every speed, the infill line distance, no
skin/skirt/retraction, a build volume around the chunk), globally and for extruder 0. The chunk is
written as an STL in mm with its lowest point on Cura's plate (z = 0, ``machine_center_is_zero``),
and the G-code is read back with the matching plate-to-world offset.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..config.slicer import SlicerConfig
from ..geometry.plan import Chunk
from .errors import CuraEngineError, SlicerError
from .gcode_reader import read_gcode
from .toolpath import Toolpath

FILAMENT_DIAMETER_MM = 1.75  # any value works: E is written and read back with the same one
INSTALL_HINT = ("install CuraEngine (Debian/Ubuntu: `apt-get install cura-engine`; the printer definitions"
                " fdmprinter.def.json and fdmextruder.def.json ship in the `cura` package under"
                " /usr/share/cura/resources/definitions) and set slicer.cura_definitions to that folder")


def find_engine(cfg: SlicerConfig) -> str | None:
    """The CuraEngine executable named by ``cfg.cura_engine`` (a path or a name on PATH), or None."""
    return shutil.which(cfg.cura_engine)


def definitions_file(cfg: SlicerConfig) -> Path:
    """``fdmprinter.def.json`` in ``cfg.cura_definitions``, or a CuraEngineError saying what is missing."""
    if not cfg.cura_definitions:
        raise CuraEngineError(f"slicer.cura_definitions is not set: {INSTALL_HINT}")
    folder = Path(cfg.cura_definitions).expanduser()
    path = folder / "fdmprinter.def.json"
    if not path.is_file():
        raise CuraEngineError(f"no fdmprinter.def.json in slicer.cura_definitions={str(folder)!r}: {INSTALL_HINT}")
    return path


def cura_available(cfg: SlicerConfig) -> bool:
    """Whether the CuraEngine backend can run with ``cfg`` (engine on PATH, definitions found)."""
    try:
        definitions_file(cfg)
    except CuraEngineError:
        return False
    return find_engine(cfg) is not None


def _text(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    return str(value)


@lru_cache(maxsize=8)
def _defaults(path: str) -> dict[str, str]:
    """Every setting of a definition file (parents and leaves) with its default value, as text."""
    data = json.loads(Path(path).read_text())
    out: dict[str, str] = {}

    def walk(node: dict) -> None:
        for key, spec in node.items():
            if "default_value" in spec:
                out[key] = _text(spec["default_value"])
            walk(spec.get("children", {}))

    for category in data.get("settings", {}).values():
        walk(category.get("children", {}))
    return out


def cura_settings(cfg: SlicerConfig, reach_mm: np.ndarray) -> dict[str, str]:
    """The settings that follow from ``cfg`` (mm, mm/s, percent), for a part within |x|, |y|, z <= ``reach_mm``."""
    w = cfg.bead_width * 1e3
    d = cfg.infill_density
    grid = cfg.infill_pattern == "grid"
    distance = 0.0 if d == 0 else w / d * (2 if grid else 1)
    a = cfg.infill_angle_deg
    angles = [a] if grid else [a, a + 90.0]
    speed, first, travel = cfg.print_speed * 1e3, cfg.first_layer_speed * 1e3, cfg.travel_speed * 1e3
    margin = 10 * w
    s: dict[str, object] = {
        "machine_width": 2 * float(reach_mm[0]) + margin, "machine_depth": 2 * float(reach_mm[1]) + margin,
        "machine_height": float(reach_mm[2]) + margin,
        "machine_center_is_zero": True, "center_object": False, "mesh_position_x": 0, "mesh_position_y": 0,
        "mesh_position_z": 0, "machine_gcode_flavor": "RepRap (Marlin/Sprinter)", "relative_extrusion": False,
        "machine_start_gcode": "", "machine_end_gcode": "", "machine_heated_bed": False,
        "machine_nozzle_size": w, "material_diameter": FILAMENT_DIAMETER_MM, "material_flow": 100,
        "material_flow_layer_0": 100, "wall_material_flow": 100, "wall_0_material_flow": 100,
        "wall_x_material_flow": 100, "infill_material_flow": 100,
        "layer_height": cfg.layer_height * 1e3, "layer_height_0": cfg.first_layer_height * 1e3,
        "infill_sparse_thickness": cfg.layer_height * 1e3, "slicing_tolerance": "middle",
        "line_width": w, "wall_line_width": w, "wall_line_width_0": w, "wall_line_width_x": w,
        "skin_line_width": w, "infill_line_width": w, "skirt_brim_line_width": w, "support_line_width": w,
        "support_interface_line_width": w, "support_roof_line_width": w, "support_bottom_line_width": w,
        "prime_tower_line_width": w, "roofing_line_width": w, "initial_layer_line_width_factor": 100,
        "wall_line_count": cfg.walls, "wall_thickness": cfg.walls * w, "wall_0_inset": 0,
        "outer_inset_first": cfg.wall_order == "outer-first", "optimize_wall_printing_order": False,
        "wall_0_wipe_dist": 0, "travel_compensate_overlapping_walls_enabled": False,
        "travel_compensate_overlapping_walls_0_enabled": False,
        "travel_compensate_overlapping_walls_x_enabled": False, "fill_outline_gaps": False,
        "fill_perimeter_gaps": "nowhere", "filter_out_tiny_gaps": True, "xy_offset": 0, "xy_offset_layer_0": 0,
        "top_bottom_thickness": 0, "top_thickness": 0, "bottom_thickness": 0, "top_layers": 0,
        "bottom_layers": 0, "roofing_layer_count": 0, "initial_bottom_layers": 0,
        "infill_sparse_density": d * 100, "infill_line_distance": distance,
        "infill_pattern": "grid" if grid else "lines", "infill_angles": json.dumps(angles),
        "infill_overlap": 0, "infill_overlap_mm": 0, "infill_wipe_dist": 0, "infill_before_walls": False,
        "zig_zaggify_infill": False, "connect_infill_polygons": False, "infill_wall_line_count": 0,
        "infill_multiplier": 1, "min_infill_area": 0, "infill_offset_x": 0, "infill_offset_y": 0,
        "infill_randomize_start_location": False, "gradual_infill_steps": 0, "infill_support_enabled": False,
        "skin_overlap": 0, "skin_overlap_mm": 0, "skin_preshrink": 0, "top_skin_preshrink": 0,
        "bottom_skin_preshrink": 0, "expand_skins_expand_distance": 0, "top_skin_expand_distance": 0,
        "bottom_skin_expand_distance": 0,
        "speed_print": speed, "speed_infill": speed, "speed_wall": speed, "speed_wall_0": speed,
        "speed_wall_x": speed, "speed_topbottom": speed, "speed_roofing": speed, "speed_layer_0": first,
        "speed_print_layer_0": first, "speed_travel_layer_0": travel, "speed_travel": travel,
        "skirt_brim_speed": first, "speed_slowdown_layers": 1, "speed_equalize_flow_enabled": False,
        "small_feature_speed_factor": 100, "small_feature_speed_factor_0": 100, "small_feature_max_length": 0,
        "cool_min_layer_time": 0, "cool_fan_enabled": False, "cool_min_speed": 0,
        "adhesion_type": "none", "skirt_line_count": 0, "brim_line_count": 0, "support_enable": False,
        "prime_tower_enable": False, "ooze_shield_enabled": False, "draft_shield_enabled": False,
        "retraction_enable": False, "retraction_hop_enabled": False, "coasting_enable": False,
        "magic_spiralize": False, "magic_mesh_surface_mode": "normal", "ironing_enabled": False,
        "z_seam_type": "shortest", "travel_avoid_other_parts": False, "retraction_combing": "off",
        "acceleration_enabled": False, "jerk_enabled": False,
    }
    return {k: _text(v) for k, v in s.items()}


def _command(engine: str, definitions: Path, settings: dict[str, str], stl: Path, out: Path) -> list[str]:
    args = [engine, "slice", "-j", str(definitions)]
    for scope in ("global", "extruder"):
        if scope == "extruder":
            args.append("-e0")
        for key, value in settings.items():
            args += ["-s", f"{key}={value}"]
    return args + ["-l", str(stl), "-o", str(out)]


def slice_chunk_cura(chunk: Chunk, cfg: SlicerConfig, workdir: str | Path | None = None) -> Toolpath:
    """Slice a chunk with CuraEngine (planar mode only) and read the G-code back into a toolpath."""
    if cfg.mode != "planar":
        raise CuraEngineError(f"the cura backend slices planar layers only; got slicer.mode={cfg.mode!r}")
    definitions = definitions_file(cfg)
    engine = find_engine(cfg)
    if engine is None:
        raise CuraEngineError(f"CuraEngine executable {cfg.cura_engine!r} not found on PATH: {INSTALL_HINT}")
    mesh = chunk.mesh
    if mesh is None or len(mesh.faces) == 0:
        raise SlicerError(f"chunk {chunk.id} has an empty mesh: nothing to slice")
    plate_to_world = np.array([0.0, 0.0, float(mesh.vertices[:, 2].min())])
    local = mesh.copy()
    local.apply_translation(-plate_to_world)
    local.apply_scale(1e3)
    settings = {**_defaults(str(definitions)), **cura_settings(cfg, np.abs(local.vertices).max(axis=0))}
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        stl, out = Path(tmp) / f"chunk_{chunk.id}.stl", Path(tmp) / f"chunk_{chunk.id}.gcode"
        local.export(stl)
        cmd = _command(engine, definitions, settings, stl, out)
        run = subprocess.run(cmd, capture_output=True, text=True, cwd=definitions.parent)
        if run.returncode != 0 or not out.is_file():
            tail = (run.stderr or run.stdout).strip().splitlines()[-5:]
            raise CuraEngineError(f"CuraEngine failed on chunk {chunk.id} (exit {run.returncode}): {' | '.join(tail)}")
        tp = read_gcode(out, filament_diameter=FILAMENT_DIAMETER_MM * 1e-3, offset=tuple(plate_to_world))
    if not math.isfinite(tp.total_volume) or not np.any(tp.extruding):
        raise SlicerError(f"CuraEngine produced no extrusion for chunk {chunk.id}")
    return tp.select(tp.layer >= 0)
