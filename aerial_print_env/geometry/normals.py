"""Sampling of the cut normals and of each normal's family of plane offsets (the paper's Section III-A).

Normals lie within ``phi_max`` of +z, so the positive side of every cut lies above its negative
side. They are sampled at one fixed angular step chosen from the count M: rings of constant polar
angle 0, step, 2 step, ... up to phi_max (the vertical normal included), each ring holding as many
azimuths over the full circle as its circumference allows at that step.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["sample_normals", "plane_offsets", "angular_step"]


def _rings(phi_max: float, step: float) -> list[tuple[float, int]]:
    if phi_max <= 0.0:
        return [(0.0, 1)]
    count = max(1, math.ceil(phi_max / step - 1e-9))
    polar = np.linspace(0.0, phi_max, count + 1)
    return [(float(p), 1 if p == 0.0 else max(3, round(2 * math.pi * math.sin(p) / step))) for p in polar]


def angular_step(m: int, phi_max: float) -> float:
    """The angular step (radians) whose ring sampling of the cap gives the count closest to ``m``."""
    if m <= 1 or phi_max <= 0.0:
        return max(phi_max, 1e-9)
    lo, hi = 1e-4, math.pi
    for _ in range(80):
        mid = math.sqrt(lo * hi)
        if sum(k for _, k in _rings(phi_max, mid)) > m:
            lo = mid
        else:
            hi = mid
    return hi


def sample_normals(m: int, phi_max: float, azimuth_phase: float = 0.0) -> np.ndarray:
    """About ``m`` unit normals within ``phi_max`` (radians) of +z at a fixed angular step, shape (M', 3)."""
    if m < 1:
        raise ValueError(f"the number of sampled normals must be >= 1, got {m}")
    if not 0.0 <= phi_max < math.pi / 2:
        raise ValueError(f"phi_max must lie in [0, pi/2), got {phi_max!r} rad")
    if m == 1:
        return np.array([[0.0, 0.0, 1.0]])
    out = []
    for polar, k in _rings(phi_max, angular_step(m, phi_max)):
        for i in range(k):
            az = azimuth_phase + 2 * math.pi * i / k
            out.append((math.sin(polar) * math.cos(az), math.sin(polar) * math.sin(az), math.cos(polar)))
    normals = np.array(out, dtype=float)
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)


def plane_offsets(vertices: np.ndarray, normal: np.ndarray, count: int, tol: float) -> np.ndarray:
    """The paper's plane family along ``normal``: vertex projections, deduplicated within ``tol``,
    the two extremes dropped (they cut nothing), thinned evenly to at most ``count`` offsets."""
    proj = np.sort(np.asarray(vertices, dtype=float) @ np.asarray(normal, dtype=float))
    if proj.size < 3:
        return np.empty(0)
    keep = np.concatenate([[True], np.diff(proj) > tol])
    unique = proj[keep]
    inner = unique[1:-1]
    inner = inner[(inner > proj[0] + tol) & (inner < proj[-1] - tol)]
    if inner.size <= count:
        return inner
    idx = np.unique(np.round(np.linspace(0, inner.size - 1, count)).astype(int))
    return inner[idx]
