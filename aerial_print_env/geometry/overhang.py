"""Overhang analysis and the choice of a chunk's build direction.

A chunk printed in layers normal to a build direction d (unit vector, the nozzle's tool axis)
needs support under every face that looks down too steeply. With the outward unit normal n of
a face and the overhang limit L (45 degrees by default, the common rule for printing without
support, the paper's phi_conn), the face **overhangs** when the angle between n and -d is
smaller than 90 deg - L, that is when

    -n . d > sin(L).

A vertical wall (n . d = 0) never overhangs, a ceiling (n = -d) always does, and a wall leaning
out by more than L from the build direction does. A face **rests** on something, and so needs no
support, when it lies on

* the ground (z = 0, facing down),
* the chunk's base (the cut plane it stands on, ``Chunk.base_plane``, facing out of the chunk), or
* a chunk printed before it: a face of the chunk on one of its ``bounds`` cut planes, facing the
  other side of the cut, is supported by the part of it that an earlier chunk's face on the same
  plane, facing back, covers. The cover is measured exactly (the polygons projected on the
  plane and intersected), so a cut face only partly covered by earlier chunks counts the rest as
  unsupported; whether an earlier chunk lies on the other side is read from the geometry, not
  assumed from the tree, because a chunk on the negative side of a cut is printed *before* the
  one on the positive side and so supports it, but not the other way round.

The **unsupported overhang area** (m^2) of a direction is the area of the overhanging faces that
rest on nothing. The **staircase error** of a direction is the standard cusp-height measure of
layered manufacturing: a surface with unit normal n sliced at layer height h leaves steps of
cusp height c = h |n . d| (0 on a wall parallel to d, h on a face parallel to the layers), except
on a face parallel to the layers at the chunk's lowest or highest level along d, which the first
layer's bottom or the last layer's top reproduces exactly (the slicer starts the stack at the
chunk's lowest point and cuts the last layer to end at its top): c = 0 there. The figure is the
area-weighted mean cusp height over the part of the chunk's surface that is the finished print's
surface (not on a cut plane: cut faces are shared with a neighbour, inside the print; not resting
on the ground) and does not overhang (overhanging faces fail in another way), in m.

:func:`choose_build` scores candidate directions (vertical, the base normal, and cones of
directions around vertical up to the arm's tilt limit) and picks, lexicographically, the least
unsupported overhang and then the least staircase error; ties (within 0.1 % of the chunk's
surface area for the overhang, 0.1 % for the staircase) keep the earlier candidate, so a chunk
that prints as well with plain horizontal layers keeps them.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Sequence

import numpy as np
import shapely

from ..config.slicer import SlicerConfig
from .plan import GROUND, BuildChoice, Chunk, ChunkPlan, DirectionScore, Plane

__all__ = [
    "VERTICAL",
    "annotate_plan",
    "base_normal",
    "candidate_directions",
    "choose_build",
    "cone_directions_of",
    "default_max_tilt",
    "exposed_mask",
    "frame_basis",
    "overhang_mask",
    "plan_builds",
    "score_direction",
    "supported_area",
    "unsupported_overhang_area",
]

VERTICAL = (0.0, 0.0, 1.0)
_PLANE_TOL = 1e-6  # m: a vertex this close to a plane lies on it (binary STL stores single precision)
_OVERHANG_TIE = 1e-3  # fraction of the chunk's surface: overhang areas closer than this tie
_STAIRCASE_TIE = 1e-3  # relative: staircase errors closer than this tie
_FLAT_TOL = 1e-6  # 1 - |n . d| below this: the face is parallel to the layers


def frame_basis(n: np.ndarray) -> np.ndarray:
    """A right-handed orthonormal basis (rows u, v, n) with n as its third row (identity for n = +z)."""
    n = np.asarray(n, dtype=float)
    n = n / np.linalg.norm(n)
    ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = ref - (ref @ n) * n
    u /= np.linalg.norm(u)
    return np.vstack([u, np.cross(n, u), n])


def base_normal(chunk: Chunk) -> np.ndarray:
    """The chunk's base normal, oriented into the chunk (towards the bulk of its vertices)."""
    plane: Plane = chunk.base_plane if chunk.base_plane is not None else GROUND
    n = plane.n / np.linalg.norm(plane.n)
    d = plane.signed_distance(chunk.mesh.vertices)
    return n if d.max() >= -d.min() else -n


def default_max_tilt() -> float:
    """The tilt limit (rad) of the default fleet and search: min(phi_conn, phi_extr), the plan's phi_max."""
    from ..config.fleet import ExtruderConfig
    from ..config.search import SearchConfig

    return SearchConfig().phi_max(ExtruderConfig().phi_extr)


def _on_plane(chunk: Chunk, plane: Plane, tol: float) -> np.ndarray:
    """Mask of the chunk's faces whose three vertices lie within ``tol`` of ``plane``."""
    dist = np.abs(plane.signed_distance(chunk.mesh.vertices))
    return (dist[chunk.mesh.faces] < tol).all(axis=1)


def _triangles_2d(chunk: Chunk, mask: np.ndarray, basis: np.ndarray) -> np.ndarray:
    """The masked faces as closed 2-D rings (k, 4, 2) in the plane spanned by basis rows u, v."""
    tri = chunk.mesh.vertices[chunk.mesh.faces[mask]] @ basis[:2].T
    return np.concatenate([tri, tri[:, :1]], axis=1)


def _covered_area(chunk: Chunk, faces: np.ndarray, plane: Plane, outward: np.ndarray,
                  earlier: Sequence[Chunk], tol: float) -> np.ndarray:
    """Per face in ``faces`` (mask), the area covered by earlier chunks' faces on ``plane`` facing back."""
    basis = frame_basis(plane.n)
    cover = []
    for other in earlier:
        lo, hi = other.mesh.bounds
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        sd = plane.signed_distance(corners)
        if sd.min() > tol or sd.max() < -tol:
            continue  # the other chunk does not reach the plane
        back = _on_plane(other, plane, tol) & (other.mesh.face_normals @ outward < 0)
        if back.any():
            cover.append(shapely.polygons(_triangles_2d(other, back, basis)))
    out = np.zeros(int(faces.sum()))
    if not cover:
        return out
    region = shapely.union_all(np.concatenate(cover))
    mine = shapely.polygons(_triangles_2d(chunk, faces, basis))
    return np.minimum(shapely.area(shapely.intersection(mine, region)), chunk.mesh.area_faces[faces])


def supported_area(chunk: Chunk, earlier: Sequence[Chunk] = (), *, ground: Plane = GROUND,
                   tol: float = _PLANE_TOL) -> np.ndarray:
    """Per face of ``chunk.mesh``, the area (m^2) that rests on the ground, the base cut or an earlier chunk.

    ``earlier`` are the chunks printed before this one (a plan's chunks of lower ``order``); without
    them only the ground and the base cut support the chunk.
    """
    mesh = chunk.mesh
    normals = mesh.face_normals
    area = mesh.area_faces
    full = _on_plane(chunk, ground, tol) & (normals @ ground.n < 0)
    if chunk.base_plane is not None:
        full |= _on_plane(chunk, chunk.base_plane, tol) & (normals @ base_normal(chunk) < 0)
    out = np.where(full, area, 0.0)
    for plane, side in chunk.bounds:
        outward = -float(side) * plane.n / np.linalg.norm(plane.n)  # from this chunk to the other side
        faces = _on_plane(chunk, plane, tol) & (normals @ outward > 0) & ~full
        if faces.any():
            out[faces] = np.maximum(out[faces], _covered_area(chunk, faces, plane, outward, earlier, tol))
    return out


def exposed_mask(chunk: Chunk, tol: float = _PLANE_TOL) -> np.ndarray:
    """Faces of the finished print's surface: those on none of the chunk's cut planes (a cut face is
    shared with a neighbouring chunk, inside the finished print)."""
    inside = np.zeros(len(chunk.mesh.faces), dtype=bool)
    for plane, _ in chunk.bounds:
        inside |= _on_plane(chunk, plane, tol)
    if chunk.base_plane is not None:
        inside |= _on_plane(chunk, chunk.base_plane, tol)
    return ~inside


def overhang_mask(normals: np.ndarray, direction: np.ndarray, limit_rad: float) -> np.ndarray:
    """Faces (outward unit ``normals``, (F, 3)) that overhang layers normal to ``direction``: -n . d > sin(limit)."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    return -(np.asarray(normals) @ d) > math.sin(limit_rad) + 1e-12


def score_direction(chunk: Chunk, supported: np.ndarray, direction: np.ndarray, limit_rad: float,
                    layer_height: float, name: str = "", exposed: np.ndarray | None = None) -> DirectionScore:
    """Unsupported overhang area (m^2) and staircase error (m) of printing ``chunk`` along ``direction``.

    ``supported`` is :func:`supported_area` of the chunk and ``exposed`` its :func:`exposed_mask`
    (computed once, they do not depend on the direction; ``exposed`` None: every face).
    """
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    normals = chunk.mesh.face_normals
    free = np.clip(chunk.mesh.area_faces - supported, 0.0, None)
    over = overhang_mask(normals, d, limit_rad)
    weight = np.where(over | (False if exposed is None else ~exposed), 0.0, free)
    total = float(weight.sum())
    along = normals @ d
    cusp = layer_height * np.abs(along)
    heights = chunk.mesh.vertices[chunk.mesh.faces] @ d  # (F, 3)
    lowest, highest = float(heights.min()), float(heights.max())
    flat = np.abs(along) > 1 - _FLAT_TOL
    exact = flat & (((heights - lowest) < _PLANE_TOL).all(axis=1) | ((highest - heights) < _PLANE_TOL).all(axis=1))
    cusp[exact] = 0.0  # the first layer's bottom and the last layer's top lie on the face: no step
    staircase = float(weight @ cusp / total) if total > 0 else 0.0
    return DirectionScore(name=name, direction=tuple(float(x) for x in d),  # type: ignore[arg-type]
                          overhang_m2=float(free[over].sum()), staircase_m=staircase)


def unsupported_overhang_area(chunk: Chunk, direction: Sequence[float] = VERTICAL, limit_deg: float = 45.0,
                              earlier: Sequence[Chunk] = ()) -> float:
    """The area (m^2) of ``chunk``'s surface that overhangs layers normal to ``direction`` and rests on nothing."""
    supported = supported_area(chunk, earlier)
    return score_direction(chunk, supported, np.asarray(direction), math.radians(limit_deg), 1.0).overhang_m2


def candidate_directions(chunk: Chunk, max_tilt_rad: float, cone_directions: int = 8,
                         cone_rings: int = 2) -> list[tuple[str, np.ndarray]]:
    """Named build directions: vertical ("planar"), the base normal ("base-parallel"), then cones.

    Ring k (1..cone_rings) tilts k / cone_rings x ``max_tilt_rad`` from vertical, with
    ``cone_directions`` azimuths evenly spaced from +x.
    """
    return [("planar", np.array(VERTICAL)), ("base-parallel", base_normal(chunk)),
            *cone_directions_of(max_tilt_rad, cone_directions, cone_rings)]


def cone_directions_of(max_tilt_rad: float, cone_directions: int = 8,
                       cone_rings: int = 2) -> list[tuple[str, np.ndarray]]:
    """The named cone directions of :func:`candidate_directions` (the part that does not depend on the
    chunk, shared with the chunker's overhang term): ring k of ``cone_rings`` at tilt k / cone_rings x
    ``max_tilt_rad``, ``cone_directions`` azimuths from +x; none when either count or the tilt is 0."""
    out = []
    if cone_directions > 0 and max_tilt_rad > 0:
        for k in range(1, cone_rings + 1):
            tilt = max_tilt_rad * k / cone_rings
            for j in range(cone_directions):
                az = 2 * math.pi * j / cone_directions
                d = np.array([math.sin(tilt) * math.cos(az), math.sin(tilt) * math.sin(az), math.cos(tilt)])
                d[np.abs(d) < 1e-15] = 0.0  # no -0.0 from cos(90 deg)
                out.append((f"tilt {math.degrees(tilt):.1f} az {math.degrees(az):.0f}", d))
    return out


def _pick(scores: Sequence[DirectionScore], surface_m2: float) -> DirectionScore:
    """Least overhang, then least staircase; near-ties keep the earlier candidate."""
    best_o = min(s.overhang_m2 for s in scores)
    eligible = [s for s in scores if s.overhang_m2 <= best_o + max(1e-9, _OVERHANG_TIE * surface_m2)]
    best_s = min(s.staircase_m for s in eligible)
    return next(s for s in eligible if s.staircase_m <= best_s * (1 + _STAIRCASE_TIE) + 1e-15)


def choose_build(chunk: Chunk, cfg: SlicerConfig, *, earlier: Sequence[Chunk] = (),
                 max_tilt_rad: float | None = None) -> BuildChoice:
    """The build direction ``cfg.mode`` gives ``chunk``, with the overhang figures it rests on.

    planar: vertical; base-parallel: the base normal; auto: the best of :func:`candidate_directions`
    (least unsupported overhang, then least staircase error). The cone's tilt limit is
    ``cfg.auto_max_tilt_deg`` when set, else ``max_tilt_rad`` (a plan's phi_max), else
    :func:`default_max_tilt`. For the fixed modes planar and base-parallel are scored for comparison.
    """
    limit = math.radians(cfg.overhang_limit_deg)
    if cfg.auto_max_tilt_deg > 0:
        max_tilt_rad = math.radians(cfg.auto_max_tilt_deg)
    elif max_tilt_rad is None:
        max_tilt_rad = default_max_tilt()
    cands = candidate_directions(chunk, max_tilt_rad, cfg.auto_cone_directions, cfg.auto_cone_rings)
    if cfg.mode != "auto":
        cands = cands[:2]
    supported = supported_area(chunk, earlier)
    exposed = exposed_mask(chunk)
    scores = tuple(score_direction(chunk, supported, d, limit, cfg.layer_height, name, exposed) for name, d in cands)
    surface = float(chunk.mesh.area)
    if cfg.mode == "auto":
        chosen = _pick(scores, surface)
    else:
        chosen = scores[0] if cfg.mode == "planar" else scores[1]
    return BuildChoice(mode=cfg.mode, overhang_limit_deg=cfg.overhang_limit_deg, layer_height=cfg.layer_height,
                       chosen=chosen, candidates=scores, surface_m2=surface, supported_m2=float(supported.sum()))


def plan_builds(plan: ChunkPlan, cfg: SlicerConfig) -> dict[int, BuildChoice]:
    """:func:`choose_build` for every chunk of ``plan``, each supported by the chunks printed before it.

    The cone's tilt limit is the plan's phi_max (the fleet's extruder limit and the connectivity
    limit) unless ``cfg.auto_max_tilt_deg`` sets one.
    """
    ordered = sorted(plan.chunks, key=lambda c: c.order)
    return {c.id: choose_build(c, cfg, earlier=ordered[:i], max_tilt_rad=plan.phi_max) for i, c in enumerate(ordered)}


def annotate_plan(plan: ChunkPlan, cfg: SlicerConfig) -> ChunkPlan:
    """The same plan with each chunk's ``build`` set by :func:`plan_builds` (written to plan.json)."""
    builds = plan_builds(plan, cfg)
    return replace(plan, chunks=tuple(replace(c, build=builds[c.id]) for c in plan.chunks))
