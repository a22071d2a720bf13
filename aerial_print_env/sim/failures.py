"""Failure events of the fleet, detected geometrically for all UAVs at once.

Each UAV is a set of spheres in its body frame: the hub, one per rotor, and a row along the arm
down to the nozzle. A UAV fails when a sphere touches the ground (the nozzle tip may touch it,
but not sink more than ``ground_penetration`` into it), a sphere of another UAV, or the printed
part (a voxel grid of the laid beads; the spheres near the nozzle are exempt, since the nozzle
prints on the part); when it tilts past ``max_tilt_deg``; or when it leaves the site. A
non-finite state is reported apart, since it ends the whole episode. The UAVs that are not checked
themselves (docked on their pads, wrecks falling or on the ground) are obstacles: a flying UAV that
touches one fails with HIT_UAV, and the UAV it hit is reported beside the code.

Wrecks: :func:`wreck_rest` tells when a falling wreck has come down (a sphere's lowest point, or the
nozzle tip, at or below the ground, or in a voxel of the part) and :func:`lying_pose` where it then
lies on the ground.
"""

from __future__ import annotations

import math

import numpy as np

from ..config.fleet import FleetConfig
from ..config.scenario import FailureConfig
from numba import njit

from .failure_codes import Failure as Failure  # re-exported: the codes live in failure_codes

# the failure codes, as compile-time constants of the kernel (their one layout: sim.failure_codes)
_F_LEFT_SITE, _F_FLIP, _F_HIT_GROUND = int(Failure.LEFT_SITE), int(Failure.FLIP), int(Failure.HIT_GROUND)
_F_HIT_UAV, _F_HIT_PART, _F_NAN = int(Failure.HIT_UAV), int(Failure.HIT_PART), int(Failure.NAN_STATE)


class UAVShape:
    """Collision spheres of one airframe: centres (S, 3) in the body frame for the arm at rest, radii (S,)."""

    def __init__(self, fleet: FleetConfig, arm_spheres: int = 6) -> None:
        u = fleet.uav
        a = u.rotor_arm / math.sqrt(2.0)
        hub = [[0.0, 0.0, 0.0]]
        rotors = [[a, a, 0.0], [-a, a, 0.0], [-a, -a, 0.0], [a, -a, 0.0]]
        self.fixed = np.array(hub + rotors)
        self.fixed_radius = np.array([0.6 * u.rotor_arm] + [u.rotor_radius] * 4)
        self.arm_fraction = np.linspace(0.0, 1.0, arm_spheres + 1)[1:]  # along body origin -> nozzle
        self.arm_radius = max(fleet.extruder.head_half_length, 0.02)
        self.exempt_near_nozzle = 2.5 * self.arm_radius + 0.01


class PartGrid:
    """Occupancy of the printed part on a voxel grid (one voxel per bead width)."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray, voxel: float) -> None:
        self.voxel = float(voxel)
        self.lo = np.asarray(lo, float) - 2 * voxel
        shape = np.ceil((np.asarray(hi, float) + 2 * voxel - self.lo) / voxel).astype(int) + 1
        self.occ = np.zeros(tuple(np.maximum(shape, 1)), dtype=bool)
        self.any = False

    def reset(self) -> None:
        self.occ[:] = False
        self.any = False

    def _index(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        idx = np.floor((p - self.lo) / self.voxel).astype(np.int64)
        inside = np.all((idx >= 0) & (idx < np.array(self.occ.shape)), axis=-1)
        return np.where(inside[..., None], idx, 0), inside

    def add(self, points: np.ndarray) -> None:
        """Mark the voxels holding these bead centres (M, 3)."""
        if len(points) == 0:
            return
        points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        self.any = mark_voxels(self.occ, self.lo, self.voxel, points) or self.any  # one compiled call


@njit("boolean(boolean[:, :, :], float64[:], float64, float64[:, :])", cache=True, nogil=True)
def mark_voxels(occ, lo, voxel, points):  # noqa: ANN001, ANN201
    """Mark the voxels of ``occ`` (origin ``lo``, edge ``voxel``) holding the points (M, 3); points
    off the grid or not finite mark nothing. Returns whether any point marked one."""
    marked = False
    for m in range(points.shape[0]):
        i = np.floor((points[m, 0] - lo[0]) / voxel) if math.isfinite(points[m, 0]) else -1.0
        j = np.floor((points[m, 1] - lo[1]) / voxel) if math.isfinite(points[m, 1]) else -1.0
        k = np.floor((points[m, 2] - lo[2]) / voxel) if math.isfinite(points[m, 2]) else -1.0
        if 0 <= i < occ.shape[0] and 0 <= j < occ.shape[1] and 0 <= k < occ.shape[2]:
            occ[int(i), int(j), int(k)] = True
            marked = True
    return marked


def detect_failures(
    shape: UAVShape,
    cfg: FailureConfig,
    pos: np.ndarray,
    rot: np.ndarray,
    nozzle: np.ndarray,
    active: np.ndarray,
    grid: PartGrid | None = None,
    nozzle_ref: np.ndarray | None = None,
    ground_penetration: float = 0.01,
    ground_drop: float = 0.02,
    obstacle: np.ndarray | None = None,
    hit: np.ndarray | None = None,
) -> np.ndarray:
    """A :class:`Failure` code per UAV (N,) for the ``active`` ones (the others get NONE).

    ``obstacle`` (N,) marks UAVs that are not checked but may be hit (docked, wrecks); ``hit``
    (N,) int64, when given, receives for each UAV flagged HIT_UAV the index of a UAV it touches
    (-1 otherwise).

    Checked in this order, the first that holds wins: leaving the site (outside ``site_radius``
    or above ``ceiling``), a flip (tilt past ``max_tilt_deg``), the ground (a sphere other than
    the nozzle's below z = 0, the nozzle tip more than ``ground_penetration`` below it, or the
    nozzle down on the ground, within ``ground_penetration``, while its reference
    ``nozzle_ref`` is more than ``ground_drop`` higher: it fell), another UAV (any two spheres
    of two UAVs overlap; both are flagged), the printed part (the centre or one of the six
    extreme points of a sphere not near the nozzle in an occupied voxel). A non-finite pose is
    NAN_STATE. One compiled call (:func:`aerial_print_env.sim.failures.failure_kernel`).
    """
    pos, rot, nozzle = (np.asarray(a, dtype=np.float64) for a in (pos, rot, nozzle))
    n = len(pos)
    code = np.zeros(n, dtype=np.int64)
    ref = pos if nozzle_ref is None else np.asarray(nozzle_ref, dtype=np.float64)
    if grid is None:
        occ, lo, voxel, occupied = _NO_GRID, np.zeros(3), 1.0, False
    else:
        occ, lo, voxel, occupied = grid.occ, grid.lo, grid.voxel, grid.any
    centres = np.empty((n, len(shape.fixed) + len(shape.arm_fraction), 3))
    other = np.full(n, -1, dtype=np.int64) if hit is None else hit
    obst = np.zeros(n, dtype=bool) if obstacle is None else np.ascontiguousarray(obstacle, dtype=bool)
    failure_kernel(pos, rot, nozzle, np.asarray(active, dtype=bool), obst, ref, nozzle_ref is not None,
                  shape.fixed, shape.fixed_radius, shape.arm_fraction, float(shape.arm_radius),
                  float(shape.exempt_near_nozzle), float(cfg.site_radius), float(cfg.ceiling),
                  math.cos(math.radians(cfg.max_tilt_deg)), float(ground_penetration), float(ground_drop),
                  occ, np.asarray(lo, dtype=np.float64), float(voxel), bool(occupied), centres, code, other)
    return code


_NO_GRID = np.zeros((1, 1, 1), dtype=bool)


@njit(cache=True, inline="always")  # inlined: a call per probe cost more than the probe
def _occupied(occ, lo, voxel, x, y, z):  # noqa: ANN001, ANN202
    i = math.floor((x - lo[0]) / voxel)
    j = math.floor((y - lo[1]) / voxel)
    k = math.floor((z - lo[2]) / voxel)
    if i < 0 or j < 0 or k < 0 or i >= occ.shape[0] or j >= occ.shape[1] or k >= occ.shape[2]:
        return False
    return occ[int(i), int(j), int(k)]


@njit("void(float64[:, :], float64[:, :, :], float64[:, :], boolean[:], boolean[:], float64[:, :], boolean,"
      " float64[:, :], float64[:], float64[:], float64, float64, float64, float64, float64, float64, float64,"
      " boolean[:, :, :], float64[:], float64, boolean, float64[:, :, :], int64[:], int64[:])", cache=True, nogil=True)
def failure_kernel(pos, rot, nozzle, active, obstacle, nozzle_ref, has_ref, fixed, fixed_radius, arm_fraction,  # noqa: ANN001, ANN201
                  arm_radius, exempt, site_radius, ceiling, cos_tilt, ground_penetration, ground_drop,  # noqa: ANN001
                  occ, lo, voxel, grid_any, centres, code, other):  # noqa: ANN001
    """The failure code of every UAV (see :func:`aerial_print_env.sim.failures.detect_failures`)
    into ``code`` (N,), and into ``other`` (N,) a UAV each HIT_UAV one touches (-1: none);
    ``centres`` (N, S, 3) is scratch for the collision spheres. ``obstacle`` UAVs (not ``active``)
    are hit but not checked."""
    n, nf, na = pos.shape[0], fixed.shape[0], arm_fraction.shape[0]
    ns = nf + na
    ok = np.zeros(n, np.bool_)  # checked: active and finite
    solid = np.zeros(n, np.bool_)  # has spheres to hit: ok, or a finite obstacle
    reach_arm = 0.0
    for u in range(n):
        code[u] = 0
        other[u] = -1
        if not active[u] and not obstacle[u]:
            continue
        finite = True
        for j in range(3):
            finite &= math.isfinite(pos[u, j]) and math.isfinite(nozzle[u, j])
            for k in range(3):
                finite &= math.isfinite(rot[u, j, k])
        if not finite:
            if active[u]:
                code[u] = _F_NAN
            continue
        ok[u] = active[u]
        solid[u] = True
        for s in range(nf):
            for j in range(3):
                centres[u, s, j] = pos[u, j] + (rot[u, j, 0] * fixed[s, 0] + rot[u, j, 1] * fixed[s, 1]
                                                + rot[u, j, 2] * fixed[s, 2])
        for s in range(na):
            for j in range(3):
                centres[u, nf + s, j] = pos[u, j] + arm_fraction[s] * (nozzle[u, j] - pos[u, j])
        d0, d1, d2 = nozzle[u, 0] - pos[u, 0], nozzle[u, 1] - pos[u, 1], nozzle[u, 2] - pos[u, 2]
        reach_arm = max(reach_arm, math.sqrt(d0 * d0 + d1 * d1 + d2 * d2))
    body_reach = 0.0
    for s in range(nf):
        r = math.sqrt(fixed[s, 0] ** 2 + fixed[s, 1] ** 2 + fixed[s, 2] ** 2) + fixed_radius[s]
        body_reach = max(body_reach, r)
    reach = 2.0 * (body_reach + reach_arm + arm_radius)
    hit_uav = np.zeros(n, np.bool_)
    for a in range(n):
        if not solid[a]:
            continue
        for b in range(a + 1, n):
            if not solid[b] or not (ok[a] or ok[b]):
                continue
            dx, dy, dz = pos[a, 0] - pos[b, 0], pos[a, 1] - pos[b, 1], pos[a, 2] - pos[b, 2]
            if not math.sqrt(dx * dx + dy * dy + dz * dz) < reach:
                continue
            touch = False
            for s in range(ns):
                ra = fixed_radius[s] if s < nf else arm_radius
                for t in range(ns):
                    rb = fixed_radius[t] if t < nf else arm_radius
                    ex = centres[a, s, 0] - centres[b, t, 0]
                    ey = centres[a, s, 1] - centres[b, t, 1]
                    ez = centres[a, s, 2] - centres[b, t, 2]
                    if math.sqrt(ex * ex + ey * ey + ez * ez) < ra + rb:
                        touch = True
            if touch:
                if ok[a]:
                    hit_uav[a] = True
                    other[a] = b if other[a] < 0 else other[a]
                if ok[b]:
                    hit_uav[b] = True
                    other[b] = a if other[b] < 0 else other[b]
    span = reach_arm + 1.0
    for u in range(n):
        if not ok[u]:
            continue
        mate = other[u]  # reported only if the UAV's code is HIT_UAV
        other[u] = -1
        p0, p1, p2 = pos[u, 0], pos[u, 1], pos[u, 2]
        if p0 * p0 + p1 * p1 > site_radius * site_radius or p2 > ceiling:
            code[u] = _F_LEFT_SITE
            continue
        if rot[u, 2, 2] < cos_tilt:
            code[u] = _F_FLIP
            continue
        low = np.inf
        for s in range(ns - 1):
            r = fixed_radius[s] if s < nf else arm_radius
            low = min(low, centres[u, s, 2] - r)
        zz = nozzle[u, 2]
        down = low < -ground_penetration or zz < -ground_penetration
        if has_ref:
            down = down or (zz < ground_penetration and nozzle_ref[u, 2] - zz > ground_drop)
        if down:
            code[u] = _F_HIT_GROUND
            continue
        if hit_uav[u]:
            code[u] = _F_HIT_UAV
            other[u] = mate
            continue
        if not grid_any:
            continue
        close = True
        for j in range(3):
            hi = lo[j] + voxel * occ.shape[j]
            close &= pos[u, j] > lo[j] - span and pos[u, j] < hi + span
        if not close:
            continue
        hit = False
        for s in range(ns):
            r = fixed_radius[s] if s < nf else arm_radius
            c0, c1, c2 = centres[u, s, 0], centres[u, s, 1], centres[u, s, 2]
            e0, e1, e2 = c0 - nozzle[u, 0], c1 - nozzle[u, 1], c2 - nozzle[u, 2]
            if not math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) > exempt + r:
                continue
            if (_occupied(occ, lo, voxel, c0, c1, c2) or _occupied(occ, lo, voxel, c0 + r, c1, c2)
                    or _occupied(occ, lo, voxel, c0 - r, c1, c2) or _occupied(occ, lo, voxel, c0, c1 + r, c2)
                    or _occupied(occ, lo, voxel, c0, c1 - r, c2) or _occupied(occ, lo, voxel, c0, c1, c2 + r)
                    or _occupied(occ, lo, voxel, c0, c1, c2 - r)):
                hit = True
                break
        if hit:
            code[u] = _F_HIT_PART


def _spheres(shape: UAVShape, pos: np.ndarray, rot: np.ndarray, nozzle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World centres (K, S, 3) and radii (S,) of the collision spheres of K UAVs (as the kernel builds them)."""
    fixed = pos[:, None, :] + np.einsum("kij,sj->ksi", rot, shape.fixed)
    arm = pos[:, None, :] + shape.arm_fraction[None, :, None] * (nozzle - pos)[:, None, :]
    radius = np.r_[shape.fixed_radius, np.full(len(shape.arm_fraction), shape.arm_radius)]
    return np.concatenate([fixed, arm], axis=1), radius


def wreck_rest(shape: UAVShape, pos: np.ndarray, rot: np.ndarray, nozzle: np.ndarray,
               grid: PartGrid | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Whether each of K falling wrecks has come down: on the ground (a sphere's lowest point or
    the nozzle tip at or below z = 0) and on the part (a sphere's lowest point, or the nozzle
    tip, in an occupied voxel); two (K,) boolean arrays."""
    pos, rot, nozzle = (np.asarray(a, float) for a in (pos, rot, nozzle))
    centre, radius = _spheres(shape, pos, rot, nozzle)
    bottom = centre.copy()
    bottom[..., 2] -= radius
    ground = (bottom[..., 2].min(axis=1) <= 0.0) | (nozzle[:, 2] <= 0.0)
    if grid is None or not grid.any:
        return ground, np.zeros(len(pos), bool)
    points = np.concatenate([bottom, nozzle[:, None, :]], axis=1)
    idx, inside = grid._index(points)
    part = (grid.occ[idx[..., 0], idx[..., 1], idx[..., 2]] & inside).any(axis=1)
    return ground, part


def lying_pose(shape: UAVShape, pos: np.ndarray, rot: np.ndarray, arm: np.ndarray) -> np.ndarray:
    """Where a wreck that came down on the ground lies: turned over (rolled half a turn about its
    body x axis, its heading kept) onto its four rotor discs, the arm ``arm`` (3,) (body origin to
    nozzle, body frame, at rest) pointing up, its lowest point on z = 0; a free joint's qpos (7,)."""
    x = np.asarray(rot, float)[:, 0]
    heading = math.atan2(x[1], x[0]) if math.hypot(x[0], x[1]) > 1e-6 else 0.0
    c, s = math.cos(heading / 2.0), math.sin(heading / 2.0)
    quat = np.array([0.0, c, s, 0.0])  # qz(heading) * qx(pi)
    ch, sh = math.cos(heading), math.sin(heading)
    rest = np.array([[ch, sh, 0.0], [sh, -ch, 0.0], [0.0, 0.0, -1.0]])  # Rz(heading) Rx(pi)
    origin = np.array([[float(pos[0]), float(pos[1]), 0.0]])
    nozzle = origin + rest @ np.asarray(arm, float)
    centre, radius = _spheres(shape, origin, rest[None], nozzle)
    low = min(float((centre[0, :, 2] - radius).min()), float(nozzle[0, 2]))
    return np.r_[origin[0, :2], -low, quat]
