"""Whether a UAV printing one chunk can clear the material of its neighbours: the rotor clearance.

The separation D keeps concurrently printing UAVs apart; it says nothing of a UAV and material
already printed. A UAV prints with its hub the arm's length above the nozzle (the arm hanging
straight down), its rotor discs reaching ``R = rotor_arm + rotor_radius`` around the hub in plan
view and hanging ``c = arm length - rotor_radius`` above the nozzle. For chunks A and B the *lead*
of B over A is the largest ``z_B - z_A`` over A's extruding points p and B's extruding points q
less than R apart in plan view. If B is printed before A and its lead exceeds c, the UAV printing
A flies its rotors into B's material. Such a pair must print A first; a pair where each leads the
other by more than c cannot be printed in either order with this airframe.

The leads come from a plan-view grid: each chunk's lowest point per cell, spread over the rotor
disc by a minimum filter, looked up at the other chunk's points (cells of ``cell`` m; the disc
is taken a cell wider than R, so a lead is never missed for the grid's sake).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
from scipy import ndimage

from ..config.fleet import FleetConfig
from ..slicing.toolpath import Toolpath


@dataclass(frozen=True)
class Clearance:
    """The rotor clearance of a plan: reach R and clearance c (m), every lead above c as
    (a, b) -> lead (m: B's material rises that far above A's within R), and the pairs that block
    each other."""

    reach_m: float
    clear_m: float
    blocking: dict[tuple[int, int], float]
    mutual: tuple[tuple[int, int], ...]

    def violated(self, start_s: Mapping[int, float]) -> list[tuple[int, int]]:
        """The blocking pairs (a, b) whose blocker b starts before a in a schedule (chunk -> start, s)."""
        return sorted((a, b) for (a, b) in self.blocking if start_s[b] < start_s[a])

    def arm_needed_m(self, rotor_radius: float) -> float:
        """The shortest arm with no pair blocking both ways (the largest mutual lead + the rotor
        radius); 0 when no pair does."""
        if not self.mutual:
            return 0.0
        return max(min(self.blocking[(a, b)], self.blocking[(b, a)]) for a, b in self.mutual) + rotor_radius

    def summary(self, start_s: Mapping[int, float], rotor_radius: float) -> str:
        """One line for the plan's report."""
        bad = self.violated(start_s)
        line = (f"rotor clearance (reach {self.reach_m:.3f} m, {self.clear_m:.3f} m above the nozzle):"
                f" {len(self.blocking)} chunk pairs where one blocks the other's UAV if printed first;"
                f" the schedule prints the blocker first in {len(bad)}")
        if bad:
            a, b = max(bad, key=lambda p: self.blocking[p])
            line += f" (worst: chunk {a} after {b}, lead {self.blocking[(a, b)]:.3f} m)"
        if self.mutual:
            line += (f"; {len(self.mutual)} pairs block each other (no safe order with this arm; an arm of"
                     f" {self.arm_needed_m(rotor_radius):.2f} m would leave none)")
        return line


def extruding_points(toolpaths: Mapping[int, Toolpath]) -> dict[int, np.ndarray]:
    """Each chunk's extruding move ends (n, 3), m."""
    return {c: np.asarray(tp.end)[tp.extruding] for c, tp in toolpaths.items()}


def _lowest_within(points: np.ndarray, reach: float, cell: float, lo: np.ndarray, shape: tuple[int, int]
                   ) -> np.ndarray:
    """The lowest z of ``points`` within ``reach`` (plan view) of each cell of a grid at ``lo``."""
    low = np.full(shape, np.inf)
    ij = np.floor((points[:, :2] - lo) / cell).astype(np.int64)
    np.minimum.at(low, (ij[:, 0], ij[:, 1]), points[:, 2])
    r = int(np.ceil(reach / cell)) + 1
    yy, xx = np.mgrid[-r:r + 1, -r:r + 1]
    disc = (xx * xx + yy * yy) * cell * cell <= (reach + cell) ** 2
    return ndimage.minimum_filter(low, footprint=disc, mode="constant", cval=np.inf)


def rotor_clearance(points: Mapping[int, np.ndarray], fleet: FleetConfig, cell: float = 0.02) -> Clearance:
    """The leads above the rotor clearance between every pair of chunks (``points``: chunk id ->
    extruding points (n, 3), m) for the fleet's airframe and arm."""
    u, arm = fleet.uav, fleet.arm
    reach = u.rotor_arm + u.rotor_radius
    clear = arm.length_to_joint + arm.length_to_nozzle - u.rotor_radius
    ids = [c for c in sorted(points) if len(points[c])]
    lo = {c: points[c].min(0) for c in ids}
    hi = {c: points[c].max(0) for c in ids}
    blocking: dict[tuple[int, int], float] = {}
    for a in ids:
        candidates = [b for b in ids if b != a and hi[b][2] > lo[a][2] + clear
                      and np.all(lo[b][:2] < hi[a][:2] + reach) and np.all(hi[b][:2] > lo[a][:2] - reach)]
        if not candidates:
            continue
        g0 = lo[a][:2] - reach - 2 * cell
        shape = tuple(int(n) for n in np.ceil((hi[a][:2] + reach + 2 * cell - g0) / cell) + 1)
        low = _lowest_within(points[a], reach, cell, g0, shape)
        for b in candidates:
            q = points[b]
            q = q[q[:, 2] > lo[a][2] + clear]
            ij = np.floor((q[:, :2] - g0) / cell).astype(np.int64)
            inside = np.all((ij >= 0) & (ij < np.array(shape)), axis=1)
            if not inside.any():
                continue
            lead = float(np.max(q[inside, 2] - low[ij[inside, 0], ij[inside, 1]]))
            if lead > clear:
                blocking[(a, b)] = lead
    mutual = tuple(sorted((a, b) for (a, b) in blocking if a < b and (b, a) in blocking))
    return Clearance(reach, clear, blocking, mutual)
