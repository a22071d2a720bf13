"""Built-in test meshes, by name: the paper's dome and a few shapes that stress the chunker.

All are closed, positively oriented solids that sit on the ground plane z = 0, built with
manifold3d (revolutions and booleans) so they are watertight by construction.

* ``dome``: the paper's hemispherical shell, outer radius 0.30 m, wall thickness solved so the
  mesh's volume is 25.24 L, about 8,000 triangles;
* ``box``: a 0.40 x 0.30 x 0.20 m block (24 L);
* ``tower``: a tall hollow cylinder, radii 0.15 / 0.11 m, 0.80 m high (about 26 L);
* ``arch``: a bridge with a half-round tunnel, non-convex, so one cut can leave two legs on one
  side (about 34 L);
* ``shelter``: a large dome, 3 m across with a 3 cm wall (about 0.415 m^3: a thin ferrocement /
  fibre-reinforced shell, t / R = 1 / 50), for fleets that print in parallel.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Callable

import manifold3d
import numpy as np
import trimesh

from .meshes import from_manifold, validate_mesh

__all__ = ["BUILTINS", "builtin_mesh", "dome_mesh", "DOME_VOLUME_M3"]

DOME_VOLUME_M3 = 25.24e-3
DOME_OUTER_RADIUS = 0.30


def _shell(outer: float, inner: float, arc_points: int, segments: int) -> manifold3d.Manifold:
    """Hemispherical shell by revolving a quarter annulus about z."""
    a = np.linspace(0.0, math.pi / 2, arc_points)
    outer_arc = np.c_[outer * np.cos(a), outer * np.sin(a)]
    inner_arc = np.c_[inner * np.cos(a), inner * np.sin(a)][::-1]
    outline = np.vstack([outer_arc, inner_arc])
    outline[np.abs(outline[:, 0]) < 1e-12, 0] = 0.0
    return manifold3d.Manifold.revolve(manifold3d.CrossSection([outline.tolist()]), segments)


def _solve_inner(outer: float, volume: float, arc_points: int, segments: int) -> float:
    """The inner radius that gives the polygonal shell exactly ``volume`` (bisection)."""
    lo, hi = 0.0, outer * 0.999
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if _shell(outer, mid, arc_points, segments).volume() > volume:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@lru_cache(maxsize=None)
def _dome() -> trimesh.Trimesh:
    inner = _solve_inner(DOME_OUTER_RADIUS, DOME_VOLUME_M3, 32, 64)
    return from_manifold(_shell(DOME_OUTER_RADIUS, inner, 32, 64))


@lru_cache(maxsize=None)
def _shelter() -> trimesh.Trimesh:
    return from_manifold(_shell(1.5, 1.47, 32, 64))


@lru_cache(maxsize=None)
def _box() -> trimesh.Trimesh:
    return from_manifold(manifold3d.Manifold.cube((0.40, 0.30, 0.20), center=True).translate((0, 0, 0.10)))


@lru_cache(maxsize=None)
def _tower() -> trimesh.Trimesh:
    ring = [[0.11, 0.0], [0.15, 0.0], [0.15, 0.80], [0.11, 0.80]]
    return from_manifold(manifold3d.Manifold.revolve(manifold3d.CrossSection([ring]), 64))


@lru_cache(maxsize=None)
def _arch() -> trimesh.Trimesh:
    block = manifold3d.Manifold.cube((0.70, 0.20, 0.35), center=True).translate((0, 0, 0.175))
    tunnel = manifold3d.Manifold.cylinder(0.30, 0.22, 0.22, 64, center=True).rotate((90.0, 0.0, 0.0))
    return from_manifold(block - tunnel)


BUILTINS: dict[str, Callable[[], trimesh.Trimesh]] = {
    "dome": _dome,
    "box": _box,
    "tower": _tower,
    "arch": _arch,
    "shelter": _shelter,
}


def builtin_mesh(name: str) -> trimesh.Trimesh:
    """A fresh copy of the built-in mesh ``name`` (validated, metres, sitting on z = 0)."""
    if name not in BUILTINS:
        raise ValueError(f"unknown built-in mesh {name!r}; choose one of {', '.join(BUILTINS)}")
    return validate_mesh(BUILTINS[name]().copy(), name=f"built-in {name!r}")


def dome_mesh() -> trimesh.Trimesh:
    """The paper's dome (25.24 L hemispherical shell, outer radius 0.30 m)."""
    return builtin_mesh("dome")
