"""Procedural structure families: seeded random domes, walls and towers of random size.

Each family is a closed solid standing on z = 0, centred on the z axis, built with manifold3d (so
it is watertight by construction), whose dimensions are drawn uniformly from the ranges below
(metres). The ranges keep a structure small, at most about 1.05 L: one tank of the default fleet
(4 L) holds it all, so it is one chunk that one UAV prints (a smaller ``fleet.capacity_l`` cuts it
into several), and a new structure's plan, G-code and print track build in about a second of one
core (``benchmarks/bench_structures.py``):

* ``dome``: a hemispherical shell, outer radius 0.07-0.11 m, wall 0.010-0.016 m (0.27-1.05 L);
* ``wall``: a straight wall, length 0.15-0.35 m, thickness 0.015-0.03 m, height 0.04-0.10 m, turned
  about z by a yaw of 0-180 degrees (0.09-1.05 L);
* ``tower``: a hollow cylinder, outer radius 0.04-0.07 m, wall 0.010-0.018 m, height 0.06-0.14 m
  (0.13-0.97 L).

:func:`draw_params` draws a family's parameters from a generator (rounded to 0.1 mm and 0.1 degree,
so that they print exactly in ``info``); :func:`family_mesh` builds the solid from them: both are pure
functions, so the same generator state gives the same structure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import manifold3d
import numpy as np
import trimesh

from .meshes import from_manifold

__all__ = ["FAMILIES", "Family", "draw_params", "family_mesh"]

ARC_POINTS = 16  # quarter-circle points of a dome's section
SEGMENTS = 48  # facets per turn of the solids of revolution: chord sag 0.11 m (1 - cos(pi / 48)) = 0.24 mm


@dataclass(frozen=True)
class Family:
    """A family's parameters and the range (lo, hi) each is drawn from (m, or degrees for ``yaw_deg``)."""

    name: str
    ranges: tuple[tuple[str, float, float], ...]
    about: str


FAMILIES: dict[str, Family] = {
    "dome": Family("dome", (("radius", 0.07, 0.11), ("thickness", 0.010, 0.016)),
                   "a hemispherical shell: outer radius, wall thickness"),
    "wall": Family("wall", (("length", 0.15, 0.35), ("thickness", 0.015, 0.03), ("height", 0.04, 0.10),
                            ("yaw_deg", 0.0, 180.0)),
                   "a straight wall: length (along x before the yaw), thickness, height, yaw about z"),
    "tower": Family("tower", (("radius", 0.04, 0.07), ("thickness", 0.010, 0.018), ("height", 0.06, 0.14)),
                    "a hollow cylinder: outer radius, wall thickness, height"),
}


def _family(name: str) -> Family:
    if name not in FAMILIES:
        raise ValueError(f"unknown structure family {name!r}; choose one of {', '.join(FAMILIES)}")
    return FAMILIES[name]


def draw_params(name: str, rng: np.random.Generator) -> dict[str, float]:
    """The parameters of one structure of family ``name``, drawn uniformly within its ranges."""
    fam = _family(name)
    out = {}
    for key, lo, hi in fam.ranges:
        digits = 1 if key.endswith("_deg") else 4  # 0.1 degree, 0.1 mm
        out[key] = float(min(hi, max(lo, round(float(rng.uniform(lo, hi)), digits))))
    return out


def _check(name: str, params: dict[str, float]) -> None:
    fam = _family(name)
    keys = [k for k, _, _ in fam.ranges]
    if sorted(params) != sorted(keys):
        raise ValueError(f"family {name!r} takes the parameters {keys}, got {sorted(params)}")
    for key, lo, hi in fam.ranges:
        v = params[key]
        if not (isinstance(v, (int, float)) and lo <= v <= hi):
            raise ValueError(f"family {name!r}: {key} = {v!r} is outside its range [{lo}, {hi}]")


def _shell(outer: float, inner: float) -> manifold3d.Manifold:
    a = np.linspace(0.0, math.pi / 2, ARC_POINTS)
    outline = np.vstack([np.c_[outer * np.cos(a), outer * np.sin(a)],
                         np.c_[inner * np.cos(a), inner * np.sin(a)][::-1]])
    outline[np.abs(outline[:, 0]) < 1e-12, 0] = 0.0
    return manifold3d.Manifold.revolve(manifold3d.CrossSection([outline.tolist()]), SEGMENTS)


def _solid(name: str, p: dict[str, float]) -> manifold3d.Manifold:
    if name == "dome":
        return _shell(p["radius"], p["radius"] - p["thickness"])
    if name == "wall":
        box = manifold3d.Manifold.cube((p["length"], p["thickness"], p["height"]), center=True)
        return box.translate((0.0, 0.0, p["height"] / 2)).rotate((0.0, 0.0, p["yaw_deg"]))
    r = p["radius"]
    ring = [[r - p["thickness"], 0.0], [r, 0.0], [r, p["height"]], [r - p["thickness"], p["height"]]]
    return manifold3d.Manifold.revolve(manifold3d.CrossSection([ring]), SEGMENTS)


def family_mesh(name: str, params: dict[str, float]) -> trimesh.Trimesh:
    """The closed solid of family ``name`` with ``params`` (from :func:`draw_params`), on z = 0."""
    _check(name, params)
    return from_manifold(_solid(name, params))
