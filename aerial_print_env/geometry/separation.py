"""Which chunks may be printed at the same time: footprints and the UAV separation distance.

A printing UAV keeps its nozzle inside its chunk, so its body centre stays within the arm's
horizontal reach ``r`` of the chunk's footprint (the chunk projected on the ground), and its
rotors within ``s + r``, with ``s`` the airframe's half span. Two UAVs printing chunks A and B
therefore keep at least ``m`` between their rotor discs whenever

    d_xy(A, B) >= D = 2 (s + r) + m,

with ``m`` the fleet's safety margin and the arm reach

    r = l_ex sin(beta) + l_g sin(min(theta_max + beta, 90 deg)),

where ``l_ex`` is the body-to-joint link, ``l_g`` the joint-to-nozzle link, ``beta`` the largest
body tilt while printing and ``theta_max`` the largest joint angle: the held tilt for a rigid
arm, and the larger of it and the plan's cut-slope limit phi_max for a passive or actuated arm
(which follows the tool axis of base-parallel layers). The footprint distance is horizontal on
purpose: a UAV above another one's chunk blows its downwash onto it whatever the height.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
import trimesh
from shapely.geometry.base import BaseGeometry

from ..config.fleet import FleetConfig


@dataclass(frozen=True)
class Separation:
    """The separation distance and the terms it is made of, all in m."""

    half_span: float
    arm_reach: float
    margin: float

    @property
    def distance(self) -> float:
        """D = 2 (s + r) + m."""
        return 2.0 * (self.half_span + self.arm_reach) + self.margin

    def to_json(self) -> dict:
        return {"distance_m": self.distance, "half_span_m": self.half_span, "arm_reach_m": self.arm_reach,
                "margin_m": self.margin, "formula": "D = 2 (s + r) + m"}


def arm_reach(fleet: FleetConfig, phi_max: float, max_body_tilt_deg: float) -> float:
    """Horizontal offset bound between the nozzle and the body centre while printing, m."""
    beta = math.radians(max_body_tilt_deg)
    theta = abs(fleet.arm.tilt)
    if fleet.arm.mode != "rigid":
        theta = max(theta, abs(phi_max))
    joint = min(theta + beta, math.pi / 2)
    return fleet.arm.length_to_joint * math.sin(beta) + fleet.arm.length_to_nozzle * math.sin(joint)


def separation(fleet: FleetConfig, phi_max: float, max_body_tilt_deg: float) -> Separation:
    """The separation rule of a fleet printing a plan with cut-slope limit ``phi_max`` (rad)."""
    return Separation(fleet.uav.size, arm_reach(fleet, phi_max, max_body_tilt_deg), fleet.safety_margin)


def footprint(mesh: trimesh.Trimesh) -> BaseGeometry:
    """The chunk's footprint: the union of its triangles projected on the ground plane."""
    tri = mesh.vertices[mesh.faces][:, :, :2]
    polys = shapely.polygons(tri)
    polys = polys[shapely.area(polys) > 0.0]
    if len(polys) == 0:
        return shapely.MultiPoint(mesh.vertices[:, :2]).convex_hull
    return shapely.make_valid(shapely.union_all(polys))


def footprint_distances(footprints: list[BaseGeometry]) -> np.ndarray:
    """Pairwise horizontal distances between footprints (n, n), m."""
    n = len(footprints)
    out = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1, n):
            out[i, j] = out[j, i] = float(footprints[i].distance(footprints[j]))
    return out


def conflict_pairs(distances: np.ndarray, min_distance: float) -> tuple[tuple[int, int], ...]:
    """Index pairs (i < j) closer than ``min_distance``: never printed at the same time."""
    n = len(distances)
    return tuple((i, j) for i in range(n) for j in range(i + 1, n) if distances[i, j] < min_distance)
