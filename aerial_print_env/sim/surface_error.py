"""Surface error of a print: how far the finished surface of the design lies from the printed material.

Why: the staircase of layered printing (planar layers on a sloped wall leave steps) is a property
of the material actually laid, so it is measured on the simulated beads, not on the toolpath.

The printed solid. Each bead of the deposition is the nozzle tip's position when its material
left the nozzle; the slicer runs the nozzle on the top of its layer, so the material of a bead
lies *behind* the tip along the tool axis d: over axial offsets [-h, 0] (h: the layer height)
and within half a bead width w / 2 of the bead's line in the plane normal to d. Consecutive beads
of one UAV on one chunk (closer than ``max_gap``) are joined into segments, so a line of beads is
a straight-sided strip one bead wide and one layer high (a flat wall printed exactly has no
scallop); an isolated bead is a short cylinder. The solid is the union of these swept prisms,
each with its bead's tool axis. That is the layer-slab model behind the classic cusp-height
measure (:mod:`aerial_print_env.geometry.overhang`), applied to where the beads really went.

The error at a point p of the design surface, with outward unit normal n, is measured along the
normal (as a probe would): if p lies inside the printed solid, the distance along +n to where the
material ends (excess, positive); if it lies outside, the distance along -n to where material
begins (gap, negative). Both are capped at ``reach``. A flat wall parallel to the tool axis and
printed exactly scores 0; a plane wall whose normal makes the angle theta with the layers' plane
(|n . d| = sin theta), printed in layers whose contour is the section at mid-layer (as the slicer
does), scores from -(h / 2) |n . d| to +(h / 2) |n . d|: the cusp of a stair straddling the
surface. :func:`surface_deviation` returns the signed errors; figures are usually the
95th percentile of their magnitude over points sampled evenly on the surface
(:func:`sample_surface`).

Numerics: the normal ray is marched in steps of ``step`` and the crossing refined by bisection
to about a thousandth of a step (a gap or a sliver thinner than a step along the ray can be
missed); the segments a ray can meet are found with a k-d tree over their midpoints; one
compiled pass over the points.
"""

from __future__ import annotations

import numpy as np
import trimesh
from numba import njit
from scipy.spatial import cKDTree

__all__ = ["bead_segments", "edge_distance", "inside_solid", "sample_surface", "surface_deviation"]


def bead_segments(centre: np.ndarray, axis: np.ndarray, group: np.ndarray | None = None,
                  max_gap: float = np.inf) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segments (a, b, d) joining consecutive beads (in the given order) of the same ``group``
    (e.g. chunk and UAV combined) that lie within ``max_gap`` of each other, d the first bead's
    unit tool axis; a bead joined to neither neighbour becomes a zero-length segment."""
    centre = np.asarray(centre, float).reshape(-1, 3)
    axis = np.asarray(axis, float).reshape(-1, 3)
    m = len(centre)
    if m == 0:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3))
    group = np.zeros(m, np.int64) if group is None else np.asarray(group).reshape(-1)
    link = np.zeros(max(m - 1, 0), bool)
    if m > 1:
        link = (group[1:] == group[:-1]) & (np.linalg.norm(centre[1:] - centre[:-1], axis=1) <= max_gap)
    linked = np.zeros(m, bool)
    linked[:-1] |= link
    linked[1:] |= link
    first = np.flatnonzero(link)
    alone = np.flatnonzero(~linked)
    a = np.concatenate([centre[first], centre[alone]])
    b = np.concatenate([centre[first + 1], centre[alone]])
    d = np.concatenate([axis[first], axis[alone]])
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    return a, b, d


@njit(cache=True, nogil=True)
def _inside(x0, x1, x2, cand, a, b, d, half_w, lo, hi):  # noqa: ANN001, ANN202
    """Whether point (x0, x1, x2) lies in the swept prism of any segment in ``cand``."""
    for k in cand:
        dx, dy, dz = d[k, 0], d[k, 1], d[k, 2]
        # in the plane normal to d: the point and the segment projected
        px, py, pz = x0 - a[k, 0], x1 - a[k, 1], x2 - a[k, 2]
        ex, ey, ez = b[k, 0] - a[k, 0], b[k, 1] - a[k, 1], b[k, 2] - a[k, 2]
        pa = px * dx + py * dy + pz * dz
        ea = ex * dx + ey * dy + ez * dz
        qx, qy, qz = px - pa * dx, py - pa * dy, pz - pa * dz
        fx, fy, fz = ex - ea * dx, ey - ea * dy, ez - ea * dz
        den = fx * fx + fy * fy + fz * fz
        t = 0.0
        if den > 0.0:
            t = min(max((qx * fx + qy * fy + qz * fz) / den, 0.0), 1.0)
        rx, ry, rz = qx - t * fx, qy - t * fy, qz - t * fz
        if rx * rx + ry * ry + rz * rz > half_w * half_w:
            continue
        s = pa - t * ea  # axial offset from the bead line at that point
        if lo <= s <= hi:
            return True
    return False


@njit(cache=True, nogil=True)
def _march(points, normals, indptr, indices, a, b, d, half_w, lo, hi, reach, step, out):  # noqa: ANN001, ANN202
    """Signed normal-ray error of each point into ``out`` (module docstring)."""
    for i in range(points.shape[0]):
        cand = indices[indptr[i]:indptr[i + 1]]
        p0, p1, p2 = points[i, 0], points[i, 1], points[i, 2]
        n0, n1, n2 = normals[i, 0], normals[i, 1], normals[i, 2]
        start = _inside(p0, p1, p2, cand, a, b, d, half_w, lo, hi)
        sign = 1.0 if start else -1.0  # inside: out along +n until it ends; outside: in along -n until it begins
        t_in, t_out = 0.0, -1.0  # last t with the start state, first t with the other
        t = step
        while t <= reach + 1e-15:
            if _inside(p0 + sign * t * n0, p1 + sign * t * n1, p2 + sign * t * n2, cand, a, b, d, half_w, lo,
                       hi) != start:
                t_out = t
                break
            t_in = t
            t += step
        if t_out < 0.0:
            out[i] = sign * reach
            continue
        for _ in range(10):
            mid = 0.5 * (t_in + t_out)
            if _inside(p0 + sign * mid * n0, p1 + sign * mid * n1, p2 + sign * mid * n2, cand, a, b, d, half_w,
                       lo, hi) == start:
                t_in = mid
            else:
                t_out = mid
        out[i] = sign * 0.5 * (t_in + t_out)


def inside_solid(points: np.ndarray, a: np.ndarray, b: np.ndarray, d: np.ndarray, bead_width: float,
                 layer_height: float) -> np.ndarray:
    """Whether each point (M, 3) lies in the printed solid of segments (a, b, d) (module docstring)."""
    points = np.ascontiguousarray(np.asarray(points, float).reshape(-1, 3))
    out = np.zeros(len(points), bool)
    if not len(a):
        return out
    cand = np.arange(len(a), dtype=np.int64)
    for i, p in enumerate(points):
        out[i] = _inside(p[0], p[1], p[2], cand, a, b, d, 0.5 * bead_width, -layer_height, 0.0)
    return out


def surface_deviation(points: np.ndarray, normals: np.ndarray, a: np.ndarray, b: np.ndarray, d: np.ndarray,
                      bead_width: float, layer_height: float, reach: float | None = None,
                      step: float | None = None) -> np.ndarray:
    """Signed error (M,), m, at design-surface points (M, 3) with outward unit normals (M, 3), of the
    printed solid of bead segments (a, b, d) from :func:`bead_segments`: positive where material
    sticks out beyond the surface, negative where it is missing; capped at ``reach`` (default 1.5
    bead widths), marched in steps of ``step`` (default a twelfth of the layer height)."""
    points = np.ascontiguousarray(np.asarray(points, float).reshape(-1, 3))
    normals = np.asarray(normals, float).reshape(-1, 3)
    normals = np.ascontiguousarray(normals / np.linalg.norm(normals, axis=1, keepdims=True))
    reach = 1.5 * bead_width if reach is None else float(reach)
    step = layer_height / 12.0 if step is None else float(step)
    out = np.full(len(points), -reach)
    if not len(points) or not len(a):
        return out
    a = np.ascontiguousarray(a, float)
    b = np.ascontiguousarray(b, float)
    d = np.ascontiguousarray(d, float)
    mid = 0.5 * (a + b)
    half_len = 0.5 * float(np.max(np.linalg.norm(b - a, axis=1)))
    # a segment whose prism meets the ray has its midpoint within this of the ray's start
    radius = reach + half_len + float(np.hypot(0.5 * bead_width, layer_height)) + 1e-9
    balls = cKDTree(mid).query_ball_point(points, radius)
    sizes = np.fromiter((len(x) for x in balls), dtype=np.int64, count=len(balls))
    indptr = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    indices = np.concatenate([np.asarray(x, np.int64) for x in balls]) if sizes.sum() else np.zeros(0, np.int64)
    _march(points, normals, indptr, indices, a, b, d, 0.5 * bead_width, -float(layer_height), 0.0, reach, step, out)
    return out


def sample_surface(mesh: trimesh.Trimesh, faces: np.ndarray, spacing: float, seed: int = 0,
                   max_points: int = 40_000) -> tuple[np.ndarray, np.ndarray]:
    """Points spread evenly by area over the masked ``faces`` of ``mesh`` (about one per spacing^2,
    at most ``max_points``; uniform within each face, a fixed seed) and their faces' outward normals."""
    faces = np.flatnonzero(np.asarray(faces, bool))
    if not len(faces):
        return np.zeros((0, 3)), np.zeros((0, 3))
    area = mesh.area_faces[faces]
    total = float(area.sum())
    count = int(min(max(round(total / spacing**2), 1), max_points))
    rng = np.random.default_rng(seed)
    pick = faces[rng.choice(len(faces), size=count, p=area / total)]
    r1, r2 = rng.random(count), rng.random(count)
    flip = r1 + r2 > 1.0
    r1[flip], r2[flip] = 1.0 - r1[flip], 1.0 - r2[flip]
    tri = mesh.triangles[pick]
    pts = tri[:, 0] + r1[:, None] * (tri[:, 1] - tri[:, 0]) + r2[:, None] * (tri[:, 2] - tri[:, 0])
    return pts, mesh.face_normals[pick]


def edge_distance(mesh: trimesh.Trimesh, points: np.ndarray, angle_deg: float = 30.0, step: float = 1e-3) -> np.ndarray:
    """Distance (M,), m, of each point to the nearest sharp edge of ``mesh`` (faces meeting at more than
    ``angle_deg``, or an open boundary), to within ``step`` / 2 (the edges are sampled every ``step``).

    Why: a bead of width w cannot fill a corner, so within about w / 2 of an edge (the chunk's own
    edges and its seams with the cut planes) the surface error is the bead's rounding, not the
    staircase of the layers; figures away from the edges isolate the staircase.
    """
    points = np.asarray(points, float).reshape(-1, 3)
    sharp = mesh.face_adjacency_edges[mesh.face_adjacency_angles > np.radians(angle_deg)]
    boundary = trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)
    edges = np.concatenate([sharp, mesh.edges_sorted[boundary]]) if len(boundary) else sharp
    if not len(edges) or not len(points):
        return np.full(len(points), np.inf)
    a, b = mesh.vertices[edges[:, 0]], mesh.vertices[edges[:, 1]]
    count = np.maximum(np.ceil(np.linalg.norm(b - a, axis=1) / step).astype(np.int64), 1) + 1
    seg = np.repeat(np.arange(len(edges)), count)
    t = (np.arange(len(seg)) - np.repeat(np.cumsum(count) - count, count)) / (count[seg] - 1)
    samples = a[seg] + t[:, None] * (b[seg] - a[seg])
    return cKDTree(samples).query(points)[0]
