"""geometry stage: meshes, plane cuts, the exact volume sweep, bin packing and the chunker's beam search.

The public entry point is :func:`chunk_mesh` (a closed mesh and a :class:`~aerial_print_env.config.Config`
in, a :class:`ChunkPlan` out); :func:`save_plan` / :func:`load_plan` write and read it.
"""

from .binpack import BinPackingTimeout, first_fit_decreasing, pack
from .builtins import BUILTINS, builtin_mesh
from .chunker import chunk_mesh
from .meshes import MeshError, load_mesh, validate_mesh
from .overhang import annotate_plan, choose_build, plan_builds, unsupported_overhang_area
from .plan import GROUND, BSPNode, BuildChoice, Chunk, ChunkPlan, DirectionScore, Plane
from .plan_io import load_plan, save_plan
from .search import InsufficientFleetError, SearchBoundError

__all__ = [
    "BUILTINS",
    "BSPNode",
    "BinPackingTimeout",
    "BuildChoice",
    "Chunk",
    "ChunkPlan",
    "DirectionScore",
    "GROUND",
    "InsufficientFleetError",
    "MeshError",
    "Plane",
    "SearchBoundError",
    "annotate_plan",
    "builtin_mesh",
    "choose_build",
    "chunk_mesh",
    "first_fit_decreasing",
    "load_mesh",
    "load_plan",
    "pack",
    "plan_builds",
    "save_plan",
    "unsupported_overhang_area",
    "validate_mesh",
]
