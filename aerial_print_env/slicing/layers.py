"""Layer geometry: the frame the layers are stacked in, their heights, and each layer's section.

A chunk is sliced in a local frame whose z axis is the build direction: world z (planar mode),
the base plane's normal (base-parallel mode) or any direction (auto mode's choice per chunk).
Layer k spans local heights (tops[k-1], tops[k]]; its contour is the mesh's section at the layer's
mid-height, and its nozzle runs at tops[k].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
import trimesh
from shapely.geometry.base import BaseGeometry
from trimesh.intersections import mesh_multiplane

from ..geometry.overhang import base_normal, frame_basis
from ..geometry.plan import Chunk
from .errors import SlicerError

__all__ = ["LayerFrame", "LayerStack", "base_normal", "frame_basis", "layer_frame", "layer_tops", "slice_layers"]

_SNAP = 1e-10  # m: section endpoints are rounded to this grid so shared endpoints coincide


@dataclass(frozen=True, eq=False)
class LayerFrame:
    """World <-> layer frame: ``local = rotation @ (world - origin)``; rotation rows are u, v, n."""

    origin: np.ndarray
    rotation: np.ndarray

    @property
    def axis(self) -> np.ndarray:
        """The build direction n (world), the nozzle's tool axis."""
        return self.rotation[2]

    def to_local(self, world: np.ndarray) -> np.ndarray:
        return (np.asarray(world, dtype=float) - self.origin) @ self.rotation.T

    def to_world(self, local: np.ndarray) -> np.ndarray:
        return np.asarray(local, dtype=float) @ self.rotation + self.origin


@dataclass(frozen=True, eq=False)
class LayerStack:
    """The layers of one chunk: nozzle heights, thicknesses and sections in the layer frame."""

    frame: LayerFrame
    tops: np.ndarray
    thickness: np.ndarray
    regions: tuple[BaseGeometry, ...]

    def __len__(self) -> int:
        return len(self.tops)


def layer_frame(chunk: Chunk, mode: str, direction: np.ndarray | None = None) -> LayerFrame:
    """The layer frame of ``chunk``: local z = 0 at its lowest point along the build direction.

    The build direction is ``direction`` when given (any unit vector: layers normal to it, the
    tool axis along it; the auto mode's choice), else the mode's: +z (planar) or the base normal
    (base-parallel).
    """
    if direction is not None:
        d = np.asarray(direction, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) < 1e-12:
            raise SlicerError(f"a build direction must be a finite non-zero 3-vector, got {direction!r}")
        rotation = frame_basis(d)
    elif mode == "planar":
        rotation = np.eye(3)
    elif mode == "base-parallel":
        rotation = frame_basis(base_normal(chunk))
    elif mode == "auto":
        raise SlicerError("slicing mode 'auto' needs the chosen build direction (see geometry.overhang.choose_build)")
    else:
        raise SlicerError(f"unknown slicing mode {mode!r} (expected 'planar', 'base-parallel' or 'auto')")
    heights = chunk.mesh.vertices @ rotation[2]
    origin = rotation[2] * heights.min()
    return LayerFrame(origin=origin, rotation=rotation)


def layer_tops(height: float, layer_height: float, first_layer_height: float) -> tuple[np.ndarray, np.ndarray]:
    """Nozzle height of each layer and its thickness: a first layer, then even layers, the last one cut to fit."""
    if not (math.isfinite(height) and height > 0):
        raise SlicerError(f"cannot stack layers in a height of {height!r} m")
    if height <= first_layer_height * (1 + 1e-9):
        tops = np.array([height])
    else:
        n_more = math.ceil((height - first_layer_height) / layer_height - 1e-6)
        tops = first_layer_height + layer_height * np.arange(n_more + 1)
        tops[-1] = height
    thickness = np.diff(tops, prepend=0.0)
    return tops, thickness


def _check_mesh(chunk: Chunk) -> trimesh.Trimesh:
    mesh = chunk.mesh
    if mesh is None or len(mesh.faces) == 0:
        raise SlicerError(f"chunk {chunk.id} has an empty mesh: nothing to slice")
    if not np.all(np.isfinite(mesh.vertices)):
        raise SlicerError(f"chunk {chunk.id} has non-finite vertex coordinates")
    extent = np.ptp(mesh.vertices, axis=0)
    if extent.min() < 1e-9:
        raise SlicerError(f"chunk {chunk.id} is degenerate: it is flat (extents {extent.round(9).tolist()} m)")
    if not mesh.is_watertight:
        raise SlicerError(f"chunk {chunk.id} mesh is not closed (watertight): its sections would be open curves")
    volume = float(mesh.volume)
    if not volume > 0:
        raise SlicerError(f"chunk {chunk.id} is degenerate: mesh volume {volume!r} m^3 (expected > 0)")
    return mesh


def _sections(mesh: trimesh.Trimesh, heights: np.ndarray) -> list[BaseGeometry]:
    """The polygons (with holes) of the local-frame mesh at each height, as shapely geometries."""
    z = mesh.vertices[:, 2]
    span = max(float(np.ptp(mesh.vertices, axis=0).max()), 1e-9)
    nudge = 1e-9 * span
    heights = heights.copy()
    for i, h in enumerate(heights):  # a plane through a vertex gives touching segments: move it off
        while np.any(np.abs(z - heights[i]) < nudge):
            heights[i] += 2 * nudge
    lines, _, _ = mesh_multiplane(mesh, [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], heights)
    out: list[BaseGeometry] = []
    for seg in lines:
        if len(seg) < 3:
            out.append(shapely.Polygon())
            continue
        seg = np.round(np.asarray(seg) / _SNAP) * _SNAP
        area = shapely.build_area(shapely.multilinestrings(seg))
        out.append(shapely.make_valid(area) if not area.is_valid else area)
    return out


def slice_layers(chunk: Chunk, mode: str, layer_height: float, first_layer_height: float,
                 direction: np.ndarray | None = None) -> LayerStack:
    """Stack the layers of ``chunk`` (normal to ``direction`` when given) and section it at each layer's mid-height."""
    mesh = _check_mesh(chunk)
    frame = layer_frame(chunk, mode, direction)
    local = trimesh.Trimesh(frame.to_local(mesh.vertices), mesh.faces, process=False)
    height = float(np.ptp(local.vertices[:, 2]))
    if height < 1e-9:
        raise SlicerError(f"chunk {chunk.id} is degenerate: it is flat (height {height:.3g} m along the build axis)")
    tops, thickness = layer_tops(height, layer_height, first_layer_height)
    regions = _sections(local, tops - thickness / 2)
    return LayerStack(frame=frame, tops=tops, thickness=thickness, regions=tuple(regions))
