"""Small chunks built in memory: a box, a cylinder, a box resting on a tilted cut, a box with a hole."""

from __future__ import annotations

import manifold3d
import numpy as np
import pytest
import trimesh

from aerial_print_env.geometry.plan import Chunk, Plane

TILT_NORMAL = np.array([0.3, 0.1, 1.0]) / np.linalg.norm([0.3, 0.1, 1.0])
TILT_POINT = np.array([0.0, 0.0, 0.05])


def _chunk(mesh: trimesh.Trimesh, cid: int = 0, base: Plane | None = None) -> Chunk:
    return Chunk(id=cid, mesh=mesh, volume_m3=float(mesh.volume), order=cid, base_plane=base)


def box_mesh(x: float = 0.20, y: float = 0.15, z: float = 0.06) -> trimesh.Trimesh:
    mesh = trimesh.creation.box(extents=(x, y, z))
    mesh.apply_translation((x / 2, y / 2, z / 2))
    return mesh


@pytest.fixture
def box_chunk() -> Chunk:
    return _chunk(box_mesh())


@pytest.fixture
def cylinder_chunk() -> Chunk:
    mesh = trimesh.creation.cylinder(radius=0.12, height=0.09, sections=96)
    mesh.apply_translation((0.3, -0.2, 0.045))
    return _chunk(mesh, cid=1)


@pytest.fixture
def tilted_chunk() -> Chunk:
    """The part of a 0.3 x 0.2 x 0.2 m box above a tilted plane: it rests on that cut."""
    solid = manifold3d.Manifold.cube((0.3, 0.2, 0.2), center=True).translate((0.0, 0.0, 0.1))
    kept = solid.trim_by_plane(tuple(TILT_NORMAL), float(TILT_NORMAL @ TILT_POINT))
    mesh_data = kept.to_mesh()
    mesh = trimesh.Trimesh(np.asarray(mesh_data.vert_properties)[:, :3], np.asarray(mesh_data.tri_verts))
    return _chunk(mesh, cid=2, base=Plane(tuple(TILT_NORMAL), tuple(TILT_POINT)))


@pytest.fixture
def ring_chunk() -> Chunk:
    """A square block with a square hole through it (a section with a hole)."""
    outer = manifold3d.Manifold.cube((0.24, 0.24, 0.048), center=True)
    hole = manifold3d.Manifold.cube((0.08, 0.08, 0.1), center=True)
    kept = (outer - hole).translate((0.0, 0.0, 0.024))
    mesh_data = kept.to_mesh()
    mesh = trimesh.Trimesh(np.asarray(mesh_data.vert_properties)[:, :3], np.asarray(mesh_data.tri_verts))
    return _chunk(mesh, cid=3)


@pytest.fixture(scope="session")
def shell_chunk() -> Chunk:
    """The top of the built-in dome (a curved shell) above a tilted cut: sloped walls, a tilted base."""
    from aerial_print_env.geometry.builtins import builtin_mesh
    from aerial_print_env.geometry.meshes import from_manifold, to_manifold

    n = np.array([0.4, -0.2, 1.0]) / np.linalg.norm([0.4, -0.2, 1.0])
    p = np.array([0.0, 0.0, 0.15])
    mesh = from_manifold(to_manifold(builtin_mesh("dome")).trim_by_plane(tuple(n), float(n @ p)))
    return _chunk(mesh, cid=4, base=Plane(tuple(n), tuple(p)))


@pytest.fixture
def make_chunk():
    """A factory: chunk around a mesh (for tests that build their own)."""
    return _chunk


@pytest.fixture
def make_box():
    """A factory: a box mesh with a corner at the origin."""
    return box_mesh


@pytest.fixture
def small_plan(box_chunk: Chunk, tilted_chunk: Chunk):
    """A two-chunk plan (a box on the ground, a chunk on a tilted cut) built in memory."""
    from aerial_print_env.geometry.plan import BSPNode, ChunkPlan

    tilted = Chunk(id=1, mesh=tilted_chunk.mesh.copy(), volume_m3=tilted_chunk.volume_m3, order=1, uav=1,
                   base_plane=tilted_chunk.base_plane, bounds=((tilted_chunk.base_plane, 1),))
    tilted.mesh.apply_translation((0.5, 0.0, 0.0))
    box = Chunk(id=0, mesh=box_chunk.mesh, volume_m3=box_chunk.volume_m3, order=0, uav=0)
    tree = BSPNode(plane=tilted_chunk.base_plane, negative=(BSPNode(chunk_id=0),), positive=(BSPNode(chunk_id=1),))
    total = box.volume_m3 + tilted.volume_m3
    return ChunkPlan(chunks=(box, tilted), tree=tree, feasible=True, cost=0.0, cv=0.0, mesh_volume_m3=total,
                     capacities_m3=(0.004, 0.004), phi_max=0.8)
