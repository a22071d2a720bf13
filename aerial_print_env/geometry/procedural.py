"""Procedurally built non-convex closed solids, for testing the chunker on shapes it has not seen.

Each builder makes a watertight solid with manifold3d booleans (so it is closed by construction),
standing on the ground plane z = 0 and scaled uniformly to a requested volume: boxes with a door and
windows cut out (hollow rooms with openings), L- and U-shaped blocks, and rings (annuli) with an
opening. Their proportions are parameters in [0, 1], so a property test can draw them; cuts through
such shapes often leave one side in several pieces, which the built-in meshes rarely do.
"""

from __future__ import annotations

import manifold3d
import trimesh

from .meshes import from_manifold

__all__ = ["SHAPES", "procedural_solid", "procedural_mesh"]

SHAPES = ("room", "l_shape", "u_shape", "ring")


def _box(x: float, y: float, z: float, at: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> manifold3d.Manifold:
    return manifold3d.Manifold.cube((x, y, z)).translate(at)


def _lerp(lo: float, hi: float, t: float) -> float:
    return lo + (hi - lo) * min(1.0, max(0.0, t))


def _room(a: float, b: float) -> manifold3d.Manifold:
    """A closed room (floor, four walls, roof) with a door in the front wall and a window in two others."""
    w, d, h = 1.0, _lerp(0.6, 1.0, a), _lerp(0.6, 1.0, b)
    t = 0.08
    solid = _box(w, d, h) - _box(w - 2 * t, d - 2 * t, h - 2 * t, (t, t, t))
    door_w, door_h = 0.25 * w, 0.6 * h
    solid -= _box(door_w, 2 * t, door_h, (_lerp(0.15, 0.6, b) * w, -0.5 * t, t))
    win = 0.2 * h
    solid -= _box(2 * t, 0.3 * d, win, (w - 1.5 * t, 0.35 * d, 0.5 * h))  # side window
    solid -= _box(0.3 * w, 2 * t, win, (_lerp(0.1, 0.6, a) * w, d - 1.5 * t, 0.45 * h))  # back window
    return solid


def _l_shape(a: float, b: float) -> manifold3d.Manifold:
    """A floor slab and one upright at its end: an L in the xz-plane, extruded along y."""
    depth = _lerp(0.2, 0.5, a)
    thick = _lerp(0.12, 0.3, b)
    return _box(1.0, depth, thick) + _box(thick, depth, 0.8, (0.0, 0.0, thick))


def _u_shape(a: float, b: float) -> manifold3d.Manifold:
    """A base bar and two uprights (a U in the xz-plane), extruded along y."""
    depth = _lerp(0.2, 0.5, a)
    thick = _lerp(0.12, 0.3, b)
    height = _lerp(0.5, 1.0, a * b)
    return (_box(1.0, depth, thick) + _box(thick, depth, height, (0.0, 0.0, thick))
            + _box(thick, depth, height, (1.0 - thick, 0.0, thick)))


def _ring(a: float, b: float) -> manifold3d.Manifold:
    """A round wall (annulus) with a doorway cut through it from the ground."""
    outer, height = 0.5, _lerp(0.3, 0.8, b)
    inner = outer * _lerp(0.6, 0.85, a)
    wall = (manifold3d.Manifold.cylinder(height, outer, outer, 48)
            - manifold3d.Manifold.cylinder(height + 0.02, inner, inner, 48).translate((0.0, 0.0, -0.01)))
    return wall - _box(0.25, outer + 0.1, 0.6 * height, (-0.125, -outer - 0.05, -0.01))


_BUILDERS = {"room": _room, "l_shape": _l_shape, "u_shape": _u_shape, "ring": _ring}


def procedural_solid(shape: str, volume_m3: float, a: float = 0.5, b: float = 0.5) -> manifold3d.Manifold:
    """The solid ``shape`` (one of :data:`SHAPES`) with proportions ``a``, ``b`` in [0, 1], scaled
    uniformly to ``volume_m3`` and standing on z = 0."""
    if shape not in _BUILDERS:
        raise ValueError(f"unknown procedural shape {shape!r}; choose one of {', '.join(SHAPES)}")
    if not volume_m3 > 0:
        raise ValueError(f"a procedural solid needs a volume > 0 m^3, got {volume_m3!r}")
    solid = _BUILDERS[shape](a, b)
    f = (volume_m3 / solid.volume()) ** (1.0 / 3.0)
    solid = solid.scale((f, f, f))
    return solid.translate((0.0, 0.0, -solid.bounding_box()[2]))


def procedural_mesh(shape: str, volume_m3: float, a: float = 0.5, b: float = 0.5) -> trimesh.Trimesh:
    """:func:`procedural_solid` as a trimesh (what :func:`~aerial_print_env.geometry.chunk_mesh` takes)."""
    return from_manifold(procedural_solid(shape, volume_m3, a, b))
