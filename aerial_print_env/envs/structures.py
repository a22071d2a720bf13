"""Structures drawn per episode (``env.structures``): which one a reset draws, and a pool of their assets.

An entry of ``env.structures`` is a built-in mesh name (``dome``, ``tower``, ...), a mesh file (STL,
OBJ or PLY in ``mesh_units``) or a procedural family ``family:dome`` / ``family:wall`` /
``family:tower`` (:mod:`aerial_print_env.geometry.families`: random dimensions within documented
ranges). :func:`draw_structure` picks an entry from the reset's generator and, for a family, its
dimensions (from that generator, or with ``env.structure_variants`` > 0 from one of that many
fixed variants, so that they repeat). :class:`StructurePool` turns a structure into its
:class:`~aerial_print_env.envs.assets.WorldAssets` with the full pipeline (chunker, slicer, task
graph and schedule, print tracks) under the env's config, keyed by the content hash of the mesh
and of every config section the products depend on, and keeps the ``env.structure_pool`` most
recently used in memory (least recently used evicted) and up to :data:`DISK_KEEP` on disk
(``<cache_dir>/structures``, apart from the config mesh's assets). Only the tracks of the chunks
an episode prints are built (:class:`~aerial_print_env.sim.track_store.TrackStore`, cached on disk per chunk).
"""

from __future__ import annotations

import hashlib
import time
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from ..config import Config, ConfigError
from ..config.env import FAMILY_PREFIX
from ..config.schema import to_mapping
from ..geometry.plan import ChunkPlan
from ..sim.track_store import TRACK_VERSION, TrackStore
from ..sim.world import rates
from .assets import (CACHE_VERSION, WorldAssets, _prune, _write, cache_dir, content_key, pipeline_settings,
                     read_assets)

__all__ = ["DISK_KEEP", "MESH_SUFFIXES", "Structure", "StructurePool", "check_structures", "draw_structure",
           "structure_key", "structure_mesh"]

DISK_KEEP = 64  # structure asset files kept on disk (a 1 L structure's are about 5 MB)
MESH_SUFFIXES = (".stl", ".obj", ".ply")
STRUCTURE_VERSION = 1  # of the structure assets' key, beside the assets' CACHE_VERSION


@dataclass(frozen=True)
class Structure:
    """One drawn structure: the ``env.structures`` entry, and for a family its dimensions."""

    entry: str
    params: tuple[tuple[str, float], ...] = ()

    @property
    def family(self) -> str | None:
        """The family's name, or None for a built-in or a mesh file."""
        return self.entry[len(FAMILY_PREFIX):] if self.entry.startswith(FAMILY_PREFIX) else None

    def to_info(self, key: str) -> dict:
        """What ``info["structure"]`` holds: the entry, the family (or None), its parameters and the assets' key."""
        return {"entry": self.entry, "family": self.family, "params": dict(self.params), "key": key}


def check_structures(config: Config) -> None:
    """Refuse an ``env.structures`` entry that names no built-in, no mesh file and no family (the
    config checks the families' names; the built-ins and files are known here)."""
    from ..geometry.builtins import BUILTINS

    for i, entry in enumerate(config.env.structures):
        if entry.startswith(FAMILY_PREFIX) or entry in BUILTINS:
            continue
        p = Path(entry).expanduser()
        where = f"config key 'env.structures[{i}]' = {entry!r}"
        if p.suffix.lower() not in MESH_SUFFIXES:
            raise ConfigError(f"{where} is no built-in mesh (known: {', '.join(BUILTINS)}), no"
                              f" 'family:<name>' and no mesh file ({', '.join(MESH_SUFFIXES)})")
        if not p.is_file():
            raise ConfigError(f"{where}: mesh file not found")


def _variant_rng(family: str, index: int) -> np.random.Generator:
    """The generator of variant ``index`` of ``family``: fixed by both alone."""
    salt = int.from_bytes(hashlib.sha256(family.encode()).digest()[:4], "little")
    return np.random.default_rng([salt, index])


def draw_structure(config: Config, rng: np.random.Generator) -> Structure:
    """The structure of one reset: an entry of ``env.structures`` and, for a family, its dimensions."""
    from ..geometry.families import draw_params

    entries = config.env.structures
    entry = entries[int(rng.integers(len(entries)))]
    if not entry.startswith(FAMILY_PREFIX):
        return Structure(entry)
    family = entry[len(FAMILY_PREFIX):]
    variants = config.env.structure_variants
    source = _variant_rng(family, int(rng.integers(variants))) if variants > 0 else rng
    return Structure(entry, tuple(draw_params(family, source).items()))


def structure_mesh(structure: Structure, config: Config) -> trimesh.Trimesh:
    """The closed mesh of ``structure`` (metres, on z = 0)."""
    from ..geometry import builtin_mesh, load_mesh
    from ..geometry.builtins import BUILTINS
    from ..geometry.families import family_mesh

    if structure.family is not None:
        return family_mesh(structure.family, dict(structure.params))
    if structure.entry in BUILTINS:
        return builtin_mesh(structure.entry)
    return load_mesh(Path(structure.entry).expanduser(), config.mesh_units, repair=config.mesh_repair,
                     max_hole_share=config.mesh_repair_max_hole, base_cut=config.mesh_base_cut)


def structure_key(mesh: trimesh.Trimesh, config: Config) -> str:
    """The content hash of a structure's assets: its mesh, and every config section they depend on."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(np.round(np.asarray(mesh.vertices, float), 9)).tobytes())
    h.update(np.ascontiguousarray(np.asarray(mesh.faces, np.int64)).tobytes())
    return content_key({"version": (CACHE_VERSION, STRUCTURE_VERSION, TRACK_VERSION), "mesh": h.hexdigest(),
                        "search": to_mapping(config.search), **pipeline_settings(config)})


def build_structure_assets(mesh: trimesh.Trimesh, config: Config, key: str,
                           stages: dict[str, float] | None = None) -> WorldAssets:
    """The pipeline on one structure: chunker plan, toolpaths (slicer), task graph and schedule;
    print tracks built lazily per chunk. ``stages`` receives each stage's wall time (s), for the benchmark."""
    from ..geometry import chunk_mesh
    from ..planning import build_task_graph
    from ..slicing.plan_slicer import slice_chunks

    stages = {} if stages is None else stages
    t0 = time.perf_counter()
    plan: ChunkPlan = chunk_mesh(mesh, config)
    t1 = time.perf_counter()
    toolpaths = slice_chunks(plan, config.slicer)
    t2 = time.perf_counter()
    graph = build_task_graph(plan, config, toolpaths)
    stages.update(chunker=t1 - t0, slicer=t2 - t1, task_graph=time.perf_counter() - t2)
    dt, _, _ = rates(config)
    tracks = TrackStore(toolpaths, config, dt, cache_dir(config) / "tracks")
    return WorldAssets(plan, dict(toolpaths), graph, tracks, key)


class StructurePool:
    """Built structures' assets by content key: ``size`` kept in memory (LRU), more on disk.

    ``builds`` counts the pipeline runs (neither cache had the structure), ``loads`` the disk hits.
    """

    def __init__(self, config: Config, size: int | None = None, use_disk: bool = True) -> None:
        self.config = config
        self.size = int(size if size is not None else config.env.structure_pool)
        self.use_disk = use_disk
        self.folder = cache_dir(config) / "structures"
        self._assets: OrderedDict[str, WorldAssets] = OrderedDict()
        self._keys: OrderedDict[Structure, str] = OrderedDict()  # structure -> key, so a hit hashes nothing
        self._saved: dict[str, int] = {}  # key -> tracks in its disk file
        self.builds = 0
        self.loads = 0
        self.last_stages: dict[str, float] = {}  # the last build's stage wall times, s

    def __len__(self) -> int:
        return len(self._assets)

    def __contains__(self, key: str) -> bool:
        return key in self._assets

    def key(self, structure: Structure) -> tuple[str, trimesh.Trimesh | None]:
        """The structure's content key, and its mesh when it had to be built for it."""
        if structure in self._keys:
            self._keys.move_to_end(structure)
            return self._keys[structure], None
        mesh = structure_mesh(structure, self.config)
        key = structure_key(mesh, self.config)
        self._keys[structure] = key
        while len(self._keys) > 4 * self.size:
            self._keys.popitem(last=False)
        return key, mesh

    def get(self, structure: Structure) -> WorldAssets:
        """The structure's assets: from memory, from disk, or built (and then kept in both)."""
        key, mesh = self.key(structure)
        if key in self._assets:
            self._assets.move_to_end(key)
            return self._assets[key]
        assets = self._load(key)
        if assets is None:
            mesh = mesh if mesh is not None else structure_mesh(structure, self.config)
            self.last_stages = {}
            assets = build_structure_assets(mesh, self.config, key, self.last_stages)
            self.builds += 1
        self._assets[key] = assets
        while len(self._assets) > self.size:
            self._assets.popitem(last=False)
        return assets

    def _path(self, key: str) -> Path:
        return self.folder / f"assets-{key}.pkl"

    def _load(self, key: str) -> WorldAssets | None:
        path = self._path(key)
        if not (self.use_disk and path.is_file()):
            return None
        assets = read_assets(path, key, self.config)
        if assets is None:
            return None  # a stale or broken file is rebuilt
        self._saved[key] = len(assets.tracks)
        self.loads += 1
        return assets

    def save(self, assets: WorldAssets) -> None:
        """Write ``assets`` to disk when they hold tracks their file lacks (an unwritable cache only costs time)."""
        if not self.use_disk or len(assets.tracks) <= self._saved.get(assets.key, -1):
            return
        _write(self._path(assets.key), assets)
        self._saved[assets.key] = len(assets.tracks)
        _prune(self.folder, DISK_KEEP)
