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
  fibre-reinforced shell, t / R = 1 / 50), for fleets that print in parallel;
* ``bridge``: two piers and a deck over a free 0.50 m span whose underside is a pointed (corbelled)
  arch of two flat soffits rising 30 degrees from the horizontal, that is leaning 60 degrees out
  from vertical: beyond a 45 degree overhang limit for horizontal layers (about 0.069 m^2 of
  overhang), printable without support when each half is built along a direction tilted 15 degrees
  or more towards the span's centre (0.76 x 0.12 x 0.33 m, about 19.8 L, for the dome's 8 x 4 L fleet);
* ``ring``: a low circular enclosure wall, mean radius 3.5 m, 3 cm thick (three beads), 6 cm high
  (ten layers), with four 2 m gateways: four separate arcs centred on +x, +y, -x, -y, about 25.0 L
  (the dome's material). Each gateway is wider than the separation D, so the arcs print side by
  side: cut once each into a ground half and a half resting on it, four chunks print at once in
  two waves (``configs/ring.yaml``, the concurrent print). Every cut of a closed ring would leave
  a rests-on edge (cut faces must slope, ``search.phi_conn_deg``), so a closed ring's arcs form a
  chain that the scheduler cannot print four at a time; the gateways break the chain.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Callable

import manifold3d
import numpy as np
import trimesh

from .meshes import from_manifold, validate_mesh

__all__ = ["BUILTINS", "builtin_mesh", "dome_mesh", "ring_mesh", "DOME_VOLUME_M3"]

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


BRIDGE_HALF_LENGTH = 0.38  # m, pier outer face to the centre
BRIDGE_HALF_SPAN = 0.25  # m, pier inner face to the centre
BRIDGE_SPRING = 0.10  # m, height of the piers' vertical inner faces (where the soffits start)
BRIDGE_SOFFIT_RISE_DEG = 30.0  # soffit slope above the horizontal: it leans 60 degrees out from vertical
BRIDGE_HEIGHT = 0.33  # m, deck top
BRIDGE_WIDTH = 0.12  # m, along y


@lru_cache(maxsize=None)
def _bridge() -> trimesh.Trimesh:
    a, big, h = BRIDGE_HALF_SPAN, BRIDGE_HALF_LENGTH, BRIDGE_HEIGHT
    apex = BRIDGE_SPRING + a * math.tan(math.radians(BRIDGE_SOFFIT_RISE_DEG))
    outline = [[-big, 0.0], [-a, 0.0], [-a, BRIDGE_SPRING], [0.0, apex], [a, BRIDGE_SPRING], [a, 0.0],
               [big, 0.0], [big, h], [-big, h]]  # the x-z section, counter-clockwise
    solid = manifold3d.Manifold.extrude(manifold3d.CrossSection([outline]), BRIDGE_WIDTH)
    return from_manifold(solid.rotate((90.0, 0.0, 0.0)).translate((0.0, BRIDGE_WIDTH / 2, 0.0)))


RING_RADIUS = 3.5  # m, mean radius of the wall
RING_THICKNESS = 0.03  # m, radial: three beads
RING_HEIGHT = 0.06  # m: ten layers
RING_GATES = 4  # gateways, evenly spaced
RING_GATE_WIDTH = 2.0  # m, chord of each gateway at the mean radius: more than the separation D
RING_SEGMENTS = 256  # facets per full turn: chord sag R (1 - cos(pi / n)) = 0.26 mm, below a bead's tolerance


def ring_mesh(radius: float = RING_RADIUS, thickness: float = RING_THICKNESS, height: float = RING_HEIGHT,
              gates: int = RING_GATES, gate_width: float = RING_GATE_WIDTH) -> trimesh.Trimesh:
    """A circular wall of mean ``radius`` broken by ``gates`` evenly spaced gateways of chord
    ``gate_width`` (m, at the mean radius): ``gates`` separate arcs, the first centred on +x."""
    if not 0 < thickness < radius or height <= 0 or gates < 1 or not 0 < gate_width < 2 * radius * math.sin(
            math.pi / gates):
        raise ValueError(f"ring_mesh: need 0 < thickness {thickness} < radius {radius}, height {height} > 0,"
                         f" gates {gates} >= 1 and 0 < gate_width {gate_width} < the spacing of the gates")
    inner, outer = radius - thickness / 2, radius + thickness / 2
    section = manifold3d.CrossSection([[[inner, 0.0], [outer, 0.0], [outer, height], [inner, height]]])
    gate = math.degrees(2.0 * math.asin(gate_width / (2.0 * radius)))
    arc = 360.0 / gates - gate
    wall = manifold3d.Manifold.revolve(section, RING_SEGMENTS, arc).rotate((0.0, 0.0, -arc / 2))  # centred on +x
    return from_manifold(sum((wall.rotate((0.0, 0.0, 360.0 * k / gates)) for k in range(1, gates)), wall))


@lru_cache(maxsize=None)
def _ring() -> trimesh.Trimesh:
    return ring_mesh()


BUILTINS: dict[str, Callable[[], trimesh.Trimesh]] = {
    "dome": _dome,
    "box": _box,
    "tower": _tower,
    "arch": _arch,
    "shelter": _shelter,
    "bridge": _bridge,
    "ring": _ring,
}


def builtin_mesh(name: str) -> trimesh.Trimesh:
    """A fresh copy of the built-in mesh ``name`` (validated, metres, sitting on z = 0)."""
    if name not in BUILTINS:
        raise ValueError(f"unknown built-in mesh {name!r}; choose one of {', '.join(BUILTINS)}")
    return validate_mesh(BUILTINS[name]().copy(), name=f"built-in {name!r}")


def dome_mesh() -> trimesh.Trimesh:
    """The paper's dome (25.24 L hemispherical shell, outer radius 0.30 m)."""
    return builtin_mesh("dome")
