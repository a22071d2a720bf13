"""The built-in slicer: a chunk and the slicer config become a toolpath.

Per layer: islands in nearest-neighbour order; in each island its wall loops (each started at the
vertex nearest the nozzle), then its infill lines (nearest neighbour, flipped to the nearer end);
straight travel moves join everything, also from one layer to the next. Material per extrusion
move is bead width x layer thickness x length, as CuraEngine computes it. Layers are numbered from
the first one that has material (a sliver under a bead's width at a tilted base prints nothing).
"""

from __future__ import annotations

import math

import numpy as np

from ..config.slicer import SlicerConfig
from ..geometry.plan import Chunk
from .errors import SlicerError
from .infill import infill_lines, order_infill
from .layers import LayerStack, slice_layers
from .toolpath import MoveType, Toolpath
from .walls import Island, islands

Path2 = tuple[MoveType, np.ndarray]  # a polyline in the layer plane, (k, 2)
_MIN_STEP = 1e-7  # m: shorter steps are merged, so every segment survives G-code's decimals


def _nearest(points: np.ndarray, pos: np.ndarray) -> tuple[int, float]:
    """Index of the row of ``points`` nearest ``pos`` and its squared distance."""
    d = np.einsum("ij,ij->i", points - pos, points - pos)
    j = int(np.argmin(d))
    return j, float(d[j])


def _rotate_ring(ring: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """The closed ring started at its vertex nearest ``pos``."""
    pts = ring[:-1]
    j, _ = _nearest(pts, pos)
    return np.vstack([pts[j:], pts[:j], pts[j:j + 1]])


def _island_paths(island: Island, pos: np.ndarray, cfg: SlicerConfig, layer: int) -> list[Path2]:
    """The polylines of one island in print order, starting near ``pos``."""
    depths = list(range(len(island.walls)))
    if cfg.wall_order == "inner-first":
        depths.reverse()
    out: list[Path2] = []
    for depth in depths:
        rings = list(island.walls[depth])
        while rings:  # the loops of one depth (outline and holes) in nearest-neighbour order
            best = min(range(len(rings)), key=lambda i: _nearest(rings[i], pos)[1])
            ring = _rotate_ring(rings.pop(best), pos)
            out.append((Island.kind(depth), ring))
            pos = ring[-1]
    seg = infill_lines(island.infill_area, cfg.bead_width, cfg.infill_density, cfg.infill_pattern,
                       math.radians(cfg.infill_angle_deg), layer)
    out.extend((MoveType.FILL, s) for s in order_infill(seg, pos))
    return out


def _layer_paths(stack: LayerStack, k: int, pos: np.ndarray, cfg: SlicerConfig) -> list[Path2]:
    """The polylines of layer ``k``, islands in nearest-neighbour order from ``pos``."""
    isl = islands(stack.regions[k], cfg.bead_width, cfg.walls)
    out: list[Path2] = []
    while isl:
        best = min(range(len(isl)), key=lambda i: _nearest(isl[i].outline, pos)[1])
        paths = _island_paths(isl.pop(best), pos, cfg, k)
        if paths:
            out.extend(paths)
            pos = paths[-1][1][-1]
    return out


def _assemble(stack: LayerStack, layers: list[list[Path2]], cfg: SlicerConfig) -> Toolpath:
    """Join the layers' polylines into one toolpath of extrusion and travel segments (world frame)."""
    xy_l, meta = [], []
    for k, paths in enumerate(layers):
        for kind, xy in paths:
            xy_l.append(xy)
            meta.append((k, int(kind)))
    if not xy_l:
        return Toolpath.empty()
    sizes = np.array([len(xy) for xy in xy_l])
    pid = np.repeat(np.arange(len(xy_l)), sizes)
    stack_of = np.array([m[0] for m in meta])
    kind_of = np.array([m[1] for m in meta])
    pts = np.column_stack([np.concatenate(xy_l), stack.tops[stack_of][pid]])
    step = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    keep = np.r_[True, (step > _MIN_STEP) | (pid[1:] != pid[:-1])]  # merge tiny steps inside a path
    pts, pid = pts[keep], pid[keep]
    counts = np.bincount(pid, minlength=len(meta))
    keep = counts[pid] >= 2  # drop paths reduced to a point
    pts, pid = pts[keep], pid[keep]
    if len(pts) < 2:
        return Toolpath.empty()
    same = pid[1:] == pid[:-1]
    seg = same | (np.linalg.norm(pts[1:] - pts[:-1], axis=1) > _MIN_STEP)
    first = np.flatnonzero(~seg) + 1  # a junction shorter than that is no travel: join the two paths
    pts[first] = pts[first - 1]
    a, b = pts[:-1], pts[1:]
    in_stack = stack_of[pid[1:]]  # a travel belongs to the layer it goes to
    layer = in_stack - stack_of.min()  # numbered from the first layer with material, as CuraEngine does
    kind = np.where(same, kind_of[pid[1:]], int(MoveType.TRAVEL))
    volume = np.where(same, np.linalg.norm(b - a, axis=1) * cfg.bead_width * stack.thickness[in_stack], 0.0)
    speed = np.where(layer == 0, cfg.first_layer_speed, cfg.print_speed)
    feed = np.where(same, speed, cfg.travel_speed)
    start, end = stack.frame.to_world(a[seg]), stack.frame.to_world(b[seg])
    return Toolpath(start=start, end=end, volume=volume[seg], feed=feed[seg].astype(float),
                    layer=layer[seg].astype(int), kind=kind[seg].astype(np.int8),
                    tool_axis=np.tile(stack.frame.axis, (len(start), 1)))


def slice_chunk(chunk: Chunk, cfg: SlicerConfig, *, direction: np.ndarray | None = None) -> Toolpath:
    """Slice one chunk into a toolpath (world frame, SI units) with the backend ``cfg.backend`` names.

    ``direction`` is the build direction of mode auto (see :func:`slice_chunk_builtin`).
    """
    if cfg.backend == "cura":
        from .cura import slice_chunk_cura

        return slice_chunk_cura(chunk, cfg)
    return slice_chunk_builtin(chunk, cfg, direction=direction)


def build_direction(chunk: Chunk, cfg: SlicerConfig, direction: np.ndarray | None = None) -> np.ndarray | None:
    """The direction to slice along: ``direction`` in mode auto, or the auto choice for the chunk alone.

    Alone, only the ground and the chunk's base support it; :func:`~.plan_slicer.slice_plan` passes
    the choice made with the chunks printed before it. For planar and base-parallel: None (the mode's own).
    """
    if cfg.mode != "auto":
        return None
    if direction is not None:
        return np.asarray(direction, dtype=float)
    from ..geometry.overhang import choose_build

    return np.asarray(choose_build(chunk, cfg).chosen.direction)


def slice_chunk_builtin(chunk: Chunk, cfg: SlicerConfig, *, direction: np.ndarray | None = None) -> Toolpath:
    """Slice one chunk into a toolpath (world frame, SI units) with the built-in slicer.

    In mode auto the layers are normal to ``direction`` (the tool axis along it); without one the
    chunk's own choice (:func:`build_direction`) is used. Other modes ignore ``direction``.
    """
    stack = slice_layers(chunk, cfg.mode, cfg.layer_height, cfg.first_layer_height,
                         build_direction(chunk, cfg, direction))
    layers: list[list[Path2]] = []
    pos = np.zeros(2)
    for k in range(len(stack)):
        paths = _layer_paths(stack, k, pos, cfg)
        layers.append(paths)
        if paths:
            pos = paths[-1][1][-1]
    tp = _assemble(stack, layers, cfg)
    if not np.any(tp.extruding):
        raise SlicerError(
            f"chunk {chunk.id} gives no printable path: every layer is narrower than the walls and bead"
            f" (bead_width={cfg.bead_width} m, walls={cfg.walls}, infill_density={cfg.infill_density})")
    return tp
