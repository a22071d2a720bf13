"""Failure events of the fleet, detected geometrically for all UAVs at once.

Each UAV is a set of spheres in its body frame: the hub, one per rotor, and a row along the arm
down to the nozzle. A UAV fails when a sphere touches the ground (the nozzle tip may touch it,
but not sink more than ``ground_penetration`` into it), a sphere of another UAV, or the printed
part (a voxel grid of the laid beads; the spheres near the nozzle are exempt, since the nozzle
prints on the part); when it tilts past ``max_tilt_deg``; or when it leaves the site. A
non-finite state is reported apart, since it ends the whole episode.
"""

from __future__ import annotations

import math

import numpy as np

from ..config.fleet import FleetConfig
from ..config.scenario import FailureConfig
from .failure_codes import Failure as Failure  # re-exported: the codes live in failure_codes
from .kernels import failure_codes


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

    Checked in this order, the first that holds wins: leaving the site (outside ``site_radius``
    or above ``ceiling``), a flip (tilt past ``max_tilt_deg``), the ground (a sphere other than
    the nozzle's below z = 0, the nozzle tip more than ``ground_penetration`` below it, or the
    nozzle down on the ground, within ``ground_penetration``, while its reference
    ``nozzle_ref`` is more than ``ground_drop`` higher: it fell), another UAV (any two spheres
    of two UAVs overlap; both are flagged), the printed part (the centre or one of the six
    extreme points of a sphere not near the nozzle in an occupied voxel). A non-finite pose is
    NAN_STATE. One compiled call (:func:`aerial_print_env.sim.kernels.failure_codes`).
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
    failure_codes(pos, rot, nozzle, np.asarray(active, dtype=bool), ref, nozzle_ref is not None,
                  shape.fixed, shape.fixed_radius, shape.arm_fraction, float(shape.arm_radius),
                  float(shape.exempt_near_nozzle), float(cfg.site_radius), float(cfg.ceiling),
                  math.cos(math.radians(cfg.max_tilt_deg)), float(ground_penetration), float(ground_drop),
                  occ, np.asarray(lo, dtype=np.float64), float(voxel), bool(occupied), centres, code)
    return code


_NO_GRID = np.zeros((1, 1, 1), dtype=bool)
