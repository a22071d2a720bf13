"""How long a chunk keeps its UAV busy: printing it, and flying between the home pad and the chunk."""

from __future__ import annotations

import numpy as np
import trimesh

from ..config.flight import FlightConfig
from ..config.fleet import FleetConfig
from ..config.slicer import SlicerConfig
from ..slicing.toolpath import Toolpath


def print_time_from_toolpath(toolpath: Toolpath) -> float:
    """Time to run a toolpath: each segment's length over its feed, summed (travel moves included), s."""
    length = toolpath.length
    moving = length > 0
    feed = toolpath.feed[moving]
    if np.any(feed <= 0):
        bad = int(np.flatnonzero(moving)[np.argmax(feed <= 0)])
        raise ValueError(
            f"toolpath segment {bad} moves {length[bad]:.6g} m with feed {float(toolpath.feed[bad])!r} m/s"
        )
    return float(np.sum(length[moving] / feed))


def print_time_flown(toolpath: Toolpath, fleet: FleetConfig, flight: FlightConfig) -> float:
    """Time from the first to the last extruding sample of the timed nozzle reference (the flight
    stage's junction speeds and acceleration limits, travel moves included), s."""
    from ..flight.trajectory import nozzle_reference  # the flight stage's own planner, so both agree

    print_time_from_toolpath(toolpath)  # same checks on the feeds
    ref = nozzle_reference(toolpath, fleet, flight)
    ext = np.flatnonzero(ref.extruding)
    if len(ext) == 0:
        return 0.0
    return float(ref.t[ext[-1]] - ref.t[ext[0]])


def estimate_print_time(material_m3: float, slicer: SlicerConfig) -> float:
    """Print time estimated from the material laid: volume over bead cross-section times print speed, s.

    This counts extrusion only (no travel moves, solid fill); slice the plan for G-code times.
    """
    if material_m3 < 0 or not np.isfinite(material_m3):
        raise ValueError(f"chunk material must be a finite volume >= 0, got {material_m3!r} m^3")
    rate = slicer.bead_width * slicer.layer_height * slicer.print_speed
    return float(material_m3 / rate)


def approach_point(mesh: trimesh.Trimesh, approach_height: float) -> np.ndarray:
    """Where a UAV arrives over a chunk: above its footprint's centre, ``approach_height`` over its top, m."""
    lo, hi = mesh.bounds
    return np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2] + approach_height])


def transit_times(points: np.ndarray, pads: np.ndarray, speed: float) -> np.ndarray:
    """One-way flight time (n_chunks, n_uavs) from each pad straight to each approach point, s."""
    if speed <= 0:
        raise ValueError(f"transit speed must be > 0, got {speed!r} m/s")
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pad = np.asarray(pads, dtype=float).reshape(-1, 3)
    return np.linalg.norm(pts[:, None, :] - pad[None, :, :], axis=-1) / speed
