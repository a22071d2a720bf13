"""A tiny world for tests and quick experiments: a 10 x 8 x 1.2 cm slab in two stacked chunks, 2 UAVs.

``parallel_env(**small_world_kwargs())`` or ``gym.make("AerialPrint-v0", **small_world_kwargs())``
build in well under a second and print the whole plan in about a minute of simulated time.
"""

from __future__ import annotations

import trimesh

from ..config.schema import merge
from ..geometry.plan import BSPNode, Chunk, ChunkPlan, Plane

SMALL_OVERRIDES: dict = {
    "fleet": {"count": 2, "capacity_l": [0.5], "pad_radius": 1.2},
    "slicer": {"walls": 1, "infill_density": 0.0, "layer_height": 0.006, "bead_width": 0.01},
}


def stacked_plan(size: tuple[float, float, float] = (0.10, 0.08, 0.012)) -> ChunkPlan:
    """A slab cut at half height: chunk 0 on the ground, chunk 1 resting on it."""
    box = trimesh.creation.box(size)
    box.apply_translation((0.0, 0.0, size[2] / 2))
    cut = Plane((0.0, 0.0, 1.0), (0.0, 0.0, size[2] / 2))
    bottom = box.slice_plane(cut.p, -cut.n, cap=True)
    top = box.slice_plane(cut.p, cut.n, cap=True)
    c0 = Chunk(0, bottom, float(bottom.volume), 0, base_plane=None, bounds=((cut, -1),))
    c1 = Chunk(1, top, float(top.volume), 1, base_plane=cut, bounds=((cut, 1),))
    tree = BSPNode(plane=cut, negative=(BSPNode(chunk_id=0),), positive=(BSPNode(chunk_id=1),))
    return ChunkPlan((c0, c1), tree, True, 0.0, 0.0, float(box.volume), (5e-4, 5e-4), 0.6)


def small_world_kwargs(**overrides: object) -> dict:
    """Environment keywords of the tiny world; ``overrides`` merge into its config overrides."""
    return {"plan": stacked_plan(), "overrides": merge(SMALL_OVERRIDES, dict(overrides))}
