"""Small in-memory toolpaths (squares, circles, a layer of a ring) for tests and benchmarks."""

from __future__ import annotations

import numpy as np

from ..slicing.toolpath import MoveType, Toolpath


def polyline_toolpath(points: np.ndarray, *, bead_width: float = 0.010, layer_height: float = 0.006,
                      feed: float = 0.1, layer: int = 0, kind: MoveType = MoveType.WALL_OUTER) -> Toolpath:
    """Extrude along ``points`` (M, 3) in order; material = bead width x layer height x length."""
    pts = np.asarray(points, float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
        raise ValueError(f"points must be an (M >= 2, 3) array, got shape {pts.shape}")
    s, e = pts[:-1], pts[1:]
    n = len(s)
    length = np.linalg.norm(e - s, axis=1)
    return Toolpath(s, e, bead_width * layer_height * length, np.full(n, feed), np.full(n, layer),
                    np.full(n, int(kind), np.int8), np.tile([0.0, 0.0, 1.0], (n, 1)))


def square(side: float = 0.2, z: float = 0.006, center: tuple[float, float] = (0.0, 0.0),
           **kw: float) -> Toolpath:
    """One closed square loop of ``side`` metres at height ``z``."""
    cx, cy = center
    h = side / 2
    pts = np.array([[cx - h, cy - h], [cx + h, cy - h], [cx + h, cy + h], [cx - h, cy + h], [cx - h, cy - h]])
    return polyline_toolpath(np.column_stack([pts, np.full(5, z)]), **kw)


def circle(radius: float = 0.15, z: float = 0.006, center: tuple[float, float] = (0.0, 0.0),
           segments: int = 90, **kw: float) -> Toolpath:
    """One closed circle of ``radius`` as ``segments`` chords."""
    a = np.linspace(0.0, 2 * np.pi, segments + 1)
    pts = np.column_stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a), np.full(len(a), z)])
    return polyline_toolpath(pts, **kw)


def ring_layer(outer_radius: float = 0.30, width: float = 0.03, z: float = 0.006,
               center: tuple[float, float] = (0.0, 0.0), bead_width: float = 0.010,
               segments: int = 120, feed: float = 0.1, travel_feed: float = 0.3) -> Toolpath:
    """One layer of a ring wall (the dome's base course): concentric circles from the outside
    in, one bead apart, joined by short travel moves."""
    n_loops = max(1, int(round(width / bead_width)))
    parts = []
    prev_end = None
    for i in range(n_loops):
        r = outer_radius - bead_width * (i + 0.5)
        loop = circle(r, z, center, segments, bead_width=bead_width, feed=feed,
                      kind=MoveType.WALL_OUTER if i == 0 else MoveType.WALL_INNER)
        if prev_end is not None:
            parts.append(Toolpath(prev_end[None], loop.start[:1], np.zeros(1), np.full(1, travel_feed),
                                  np.zeros(1, int), np.full(1, int(MoveType.TRAVEL), np.int8),
                                  np.array([[0.0, 0.0, 1.0]])))
        parts.append(loop)
        prev_end = loop.end[-1]
    return Toolpath.concatenate(parts)
