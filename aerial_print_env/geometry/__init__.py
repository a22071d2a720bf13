"""geometry stage: meshes, plane cuts, the exact volume sweep, bin packing and the chunker's beam search.

The public entry point is :func:`chunk_mesh` (a closed mesh and a :class:`~aerial_print_env.config.Config`
in, a :class:`ChunkPlan` out); :func:`save_plan` / :func:`load_plan` write and read it.
"""

from .binpack import BinPackingTimeout, first_fit_decreasing, pack
from .builtins import BUILTINS, builtin_mesh
from .chunker import chunk_mesh
from .meshes import MeshError, load_mesh, validate_mesh
from .plan import GROUND, BSPNode, Chunk, ChunkPlan, Plane
from .plan_io import load_plan, save_plan
from .search import InsufficientFleetError, SearchBoundError

__all__ = [
    "BUILTINS",
    "BSPNode",
    "BinPackingTimeout",
    "Chunk",
    "ChunkPlan",
    "GROUND",
    "InsufficientFleetError",
    "MeshError",
    "Plane",
    "SearchBoundError",
    "builtin_mesh",
    "chunk_mesh",
    "first_fit_decreasing",
    "load_mesh",
    "load_plan",
    "pack",
    "save_plan",
    "validate_mesh",
]
