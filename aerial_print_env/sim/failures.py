"""Failure events of the fleet, detected geometrically for all UAVs at once.

Each UAV is a set of spheres in its body frame: the hub, one per rotor, and a row along the arm
down to the nozzle. A UAV fails when a sphere touches the ground (the nozzle tip may touch it,
but not sink more than ``ground_penetration`` into it), a sphere of another UAV, or the printed
part (a voxel grid of the laid beads; the spheres near the nozzle are exempt, since the nozzle
prints on the part); when it tilts past ``max_tilt_deg``; or when it leaves the site. A
non-finite state is reported apart, since it ends the whole episode.
"""

from __future__ import annotations

import enum
import math

import numpy as np

from ..config.fleet import FleetConfig
from ..config.scenario import FailureConfig


class Failure(enum.IntEnum):
    """Why a UAV was terminated (0: it was not)."""

    NONE = 0
    HIT_GROUND = 1
    HIT_UAV = 2
    HIT_PART = 3
    FLIP = 4
    LEFT_SITE = 5
    NAN_STATE = 6

    @property
    def reason(self) -> str:
        return self.name.lower()


class UAVShape:
    """Collision spheres of one airframe: centres (S, 3) in the body frame for the arm at rest, radii (S,)."""

    def __init__(self, fleet: FleetConfig, arm_spheres: int = 6) -> None:
        u, arm = fleet.uav, fleet.arm
        a = u.rotor_arm / math.sqrt(2.0)
        hub = [[0.0, 0.0, 0.0]]
        rotors = [[a, a, 0.0], [-a, a, 0.0], [-a, -a, 0.0], [a, -a, 0.0]]
        self.fixed = np.array(hub + rotors)
        self.fixed_radius = np.array([0.6 * u.rotor_arm] + [u.rotor_radius] * 4)
        self.arm_fraction = np.linspace(0.0, 1.0, arm_spheres + 1)[1:]  # along body origin -> nozzle
        self.arm_radius = max(fleet.extruder.head_half_length, 0.02)
        self.exempt_near_nozzle = 2.5 * self.arm_radius + 0.01

    def spheres(self, pos: np.ndarray, rot: np.ndarray, nozzle: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World centres (N, S, 3), radii (S,) and an arm mask (S,) for N UAVs."""
        fixed = pos[:, None, :] + np.einsum("nij,sj->nsi", rot, self.fixed)
        arm = pos[:, None, :] + self.arm_fraction[None, :, None] * (nozzle - pos)[:, None, :]
        centres = np.concatenate([fixed, arm], axis=1)
        radii = np.concatenate([self.fixed_radius, np.full(len(self.arm_fraction), self.arm_radius)])
        is_arm = np.r_[np.zeros(len(self.fixed), bool), np.ones(len(self.arm_fraction), bool)]
        return centres, radii, is_arm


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
        idx, inside = self._index(np.asarray(points, float))
        idx = idx[inside]
        self.occ[idx[:, 0], idx[:, 1], idx[:, 2]] = True
        self.any = self.any or bool(len(idx))

    def occupied(self, points: np.ndarray) -> np.ndarray:
        """Whether each point (..., 3) lies in an occupied voxel."""
        idx, inside = self._index(np.asarray(points, float))
        return inside & self.occ[idx[..., 0], idx[..., 1], idx[..., 2]]


_PROBES = np.array([[0, 0, 0], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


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
) -> np.ndarray:
    """A :class:`Failure` code per UAV (N,) for the ``active`` ones (the others get NONE).

    On the ground: a sphere other than the nozzle's below z = 0, the nozzle tip more than
    ``ground_penetration`` below it, or the nozzle down on the ground (within ``ground_penetration``)
    while its reference (``nozzle_ref``) is more than ``ground_drop`` higher: it fell.
    """
    n = len(pos)
    code = np.zeros(n, dtype=np.int64)
    finite = np.isfinite(pos).all(axis=1) & np.isfinite(rot).all(axis=(1, 2)) & np.isfinite(nozzle).all(axis=1)
    code[active & ~finite] = Failure.NAN_STATE
    ok = np.flatnonzero(active & finite)
    if len(ok) == 0:
        return code
    p, r, z = pos[ok], rot[ok], nozzle[ok]
    centres, radii, _ = shape.spheres(p, r, z)
    found = np.zeros(len(ok), dtype=np.int64)

    def flag(mask: np.ndarray, reason: Failure) -> None:
        found[mask & (found == 0)] = reason

    flag((p[:, 0] ** 2 + p[:, 1] ** 2 > cfg.site_radius ** 2) | (p[:, 2] > cfg.ceiling), Failure.LEFT_SITE)
    flag(r[:, 2, 2] < math.cos(math.radians(cfg.max_tilt_deg)), Failure.FLIP)
    # the ground: no sphere but the nozzle's may reach below z = 0; the nozzle tip may touch, not sink in
    low = (centres[:, :-1, 2] - radii[None, :-1]).min(axis=1)
    down = (low < -ground_penetration) | (z[:, 2] < -ground_penetration)
    if nozzle_ref is not None:
        zr = nozzle_ref[ok, 2]
        down |= (z[:, 2] < ground_penetration) & (zr - z[:, 2] > ground_drop)
    flag(down, Failure.HIT_GROUND)
    # other UAVs: only pairs whose bodies are close enough for any of their spheres to touch
    if len(ok) > 1:
        reach = 2.0 * (float(np.max(np.linalg.norm(shape.fixed, axis=1) + shape.fixed_radius))
                       + float(np.max(np.linalg.norm(z - p, axis=1))) + shape.arm_radius)
        dp = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
        near = np.argwhere(np.triu(dp < reach, 1))
        if len(near):
            a, b = near[:, 0], near[:, 1]
            d = np.linalg.norm(centres[a][:, :, None, :] - centres[b][:, None, :, :], axis=3)
            touch = (d < radii[None, :, None] + radii[None, None, :]).any(axis=(1, 2))
            hit_uav = np.zeros(len(ok), bool)
            hit_uav[a[touch]] = True
            hit_uav[b[touch]] = True
            flag(hit_uav, Failure.HIT_UAV)
    # the printed part: probe each sphere's centre and six extreme points, away from the nozzle
    if grid is not None and grid.any:
        lo, hi = grid.lo, grid.lo + grid.voxel * np.array(grid.occ.shape)
        span = float(np.max(np.linalg.norm(z - p, axis=1))) + 1.0
        close = np.all((p > lo - span) & (p < hi + span), axis=1)
        if close.any():
            c, zc = centres[close], z[close]
            far = np.linalg.norm(c - zc[:, None, :], axis=2) > shape.exempt_near_nozzle + radii[None, :]
            probes = c[:, :, None, :] + radii[None, :, None, None] * _PROBES[None, None, :, :]
            hit = np.zeros(len(ok), bool)
            hit[close] = (grid.occupied(probes).any(axis=2) & far).any(axis=1)
            flag(hit, Failure.HIT_PART)
    code[ok] = found
    return code
