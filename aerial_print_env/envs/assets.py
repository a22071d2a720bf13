"""What an environment needs before its first reset: plan, toolpaths, task graph and print tracks.

The print tracks are a :class:`~aerial_print_env.sim.track_store.TrackStore`: each chunk's track
is built or loaded when a UAV needs it and cached on disk per chunk (``<cache>/tracks``), so an
episode holds only the tracks in flight; the assets' pickle holds no track.

Built once per environment and cached by content hash, in memory (per process) and on disk
(``env.cache_dir``, else ``$AERIAL_PRINT_CACHE``, else ``~/.cache/aerial_print_env``), so that the
chunker, the scheduler, the slicer and the reference generation never run on ``reset``. The
key covers the plan's content (chunk meshes, ids, bases) or, without a plan, the mesh and the
search settings, plus every config section the products depend on (fleet, search, slicer,
flight, schedule) and the scenario's effective arm mode (an actuated arm's tracks follow the
tool axis); the other scenario and env settings are not part of it.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import Config
from ..config.schema import to_mapping
from ..geometry.plan import ChunkPlan
from ..planning.taskgraph import TaskGraph
from ..sim.metrics import PathDistance
from ..sim.track_store import TRACK_VERSION, TrackStore
from ..sim.world import rates
from ..slicing.toolpath import Toolpath

CACHE_VERSION = 5  # 3: reference rows gained PATH_S; 4: ARM_ANGLE, ARM_SERVO, TOOL_AXIS; 5: tracks per chunk
CACHE_KEEP = 4  # newest asset files kept on disk (without their tracks, a few MB)
_MEMORY: dict[str, "WorldAssets"] = {}


@dataclass(frozen=True, eq=False)
class WorldAssets:
    """The products of the pipeline that an episode runs on."""

    plan: ChunkPlan
    toolpaths: dict[int, Toolpath]
    graph: TaskGraph
    tracks: TrackStore
    key: str

    def paths(self, bead_width: float) -> dict[int, PathDistance]:
        """Per-chunk distance structures for the metrics (built on demand, not cached on disk)."""
        return {cid: PathDistance(tp, bead_width) for cid, tp in self.toolpaths.items()}


def cache_dir(config: Config) -> Path:
    """Where cached assets live."""
    if config.env.cache_dir:
        return Path(config.env.cache_dir).expanduser()
    env = os.environ.get("AERIAL_PRINT_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "aerial_print_env"


def plan_digest(plan: ChunkPlan) -> str:
    """A hash of the plan's chunks: ids, order, meshes and base planes."""
    h = hashlib.sha256()
    for c in plan.chunks:
        h.update(f"{c.id}:{c.order}:{c.uav}:{c.base_plane}".encode())
        h.update(np.ascontiguousarray(np.round(np.asarray(c.mesh.vertices, float), 9)).tobytes())
        h.update(np.ascontiguousarray(np.asarray(c.mesh.faces, np.int64)).tobytes())
    return h.hexdigest()


def _mesh_digest(config: Config) -> str:
    p = Path(config.mesh)
    if p.suffix and p.is_file():
        return hashlib.sha256(p.read_bytes()).hexdigest()
    return f"builtin:{config.mesh}"


def _mesh_changes_key(config: Config) -> tuple:
    """What of the hole repair and the base cut the mesh depends on: nothing without them, so older
    cache keys stay valid."""
    repair = ("mesh_repair", config.mesh_repair_max_hole) if config.mesh_repair else ()
    return repair + (("mesh_base_cut", config.mesh_base_cut) if config.mesh_base_cut else ())


def pipeline_settings(config: Config) -> dict:
    """The config that shapes a plan's products (toolpaths, task graph, tracks), as hashable parts of
    a cache key: one list for every key built on it."""
    dt, _, _ = rates(config)
    return {
        "fleet": to_mapping(config.fleet),
        "slicer": to_mapping(config.slicer),
        "flight": to_mapping(config.flight),
        "schedule": to_mapping(config.schedule),
        "controller_dt": dt,
        # an actuated arm's tracks follow the tool axis
        "arm_follows_tool_axis": config.scenario.effective_arm_mode(config.fleet.arm.mode) == "actuated",
    }


def content_key(parts: dict) -> str:
    """The 24-hex-digit hash of a cache key's parts."""
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()[:24]


def assets_key(config: Config, plan: ChunkPlan | None) -> str:
    """The content hash of what the assets depend on."""
    return content_key({
        "version": (CACHE_VERSION, TRACK_VERSION),  # a pickled TrackStore holds its tracks' keys
        "plan": plan_digest(plan) if plan is not None else None,
        "mesh": None if plan is not None else (_mesh_digest(config), config.mesh_units, to_mapping(config.search),
                                               *_mesh_changes_key(config)),
        **pipeline_settings(config),
    })


def _make_plan(config: Config, use_cache: bool) -> ChunkPlan:
    """The chunker's plan of the config's mesh, cached on disk by mesh, search and fleet."""
    from ..geometry import builtin_mesh, chunk_mesh, load_mesh
    from ..geometry.builtins import BUILTINS

    key = hashlib.sha256(json.dumps([_mesh_digest(config), config.mesh_units, to_mapping(config.search),
                                     to_mapping(config.fleet), *_mesh_changes_key(config)],
                                    sort_keys=True).encode()).hexdigest()[:24]
    path = cache_dir(config) / f"plan-{key}.pkl"
    if use_cache and path.is_file():
        plan = read_cached(path)
        if isinstance(plan, ChunkPlan):
            return plan  # else rebuilt below
    mesh = builtin_mesh(config.mesh) if config.mesh in BUILTINS else load_mesh(
        config.mesh, config.mesh_units, repair=config.mesh_repair, max_hole_share=config.mesh_repair_max_hole,
        base_cut=config.mesh_base_cut)
    plan = chunk_mesh(mesh, config)
    if use_cache:
        _write(path, plan)
    return plan


def read_cached(path: Path) -> object | None:
    """A cache file's pickled object, or None when it is missing, unreadable or broken (truncated,
    corrupt, or written by other code): a broken cache is rebuilt, never an error. Touched when read,
    so that pruning keeps it (a cache that cannot be touched only loses that)."""
    try:
        with path.open("rb") as fh:
            obj = pickle.load(fh)
    except Exception:
        return None
    try:
        os.utime(path)
    except OSError:  # read-only, or pruned by another process meanwhile: never recreated empty
        pass
    return obj


def read_assets(path: Path, key: str, config: Config) -> "WorldAssets | None":
    """The world assets cached at ``path`` under ``key``, their tracks found in this cache
    (:func:`rehome_tracks`); None for a stale or broken file (the caller rebuilds it)."""
    assets = read_cached(path)
    if not (isinstance(assets, WorldAssets) and assets.key == key):
        return None
    return rehome_tracks(assets, config)


def rehome_tracks(assets: WorldAssets, config: Config) -> WorldAssets:
    """Loaded assets read and write their tracks under this config's cache folder, not the folder
    of the process that built them (a cache moved, or mounted elsewhere on another machine)."""
    if assets.tracks.folder is not None:
        assets.tracks.folder = cache_dir(config) / "tracks"
    return assets


def _write(path: Path, obj: object) -> None:
    """Pickle ``obj`` to ``path`` atomically; an unwritable cache only costs time."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
        with tmp.open("wb") as fh:
            pickle.dump(obj, fh, protocol=pickle.HIGHEST_PROTOCOL)
        tmp.replace(path)
    except OSError:
        pass


def build_assets(config: Config, plan: ChunkPlan | None = None, toolpaths: dict[int, Toolpath] | None = None,
                 graph: TaskGraph | None = None, use_cache: bool = True) -> WorldAssets:
    """Plan (chunker when ``plan`` is None), toolpaths (slicer when not given), task graph, tracks."""
    key = assets_key(config, plan)
    if toolpaths is not None:
        th = hashlib.sha256()
        for cid in sorted(toolpaths):
            tp = toolpaths[cid]
            th.update(str(cid).encode())
            for f in ("start", "end", "volume", "feed", "layer", "kind", "tool_axis"):
                th.update(np.ascontiguousarray(getattr(tp, f)).tobytes())
        key = hashlib.sha256((key + th.hexdigest()).encode()).hexdigest()[:24]
    if graph is not None:
        key = hashlib.sha256((key + json.dumps(graph.to_json(), sort_keys=True)).encode()).hexdigest()[:24]
    if use_cache and key in _MEMORY:
        return _MEMORY[key]
    path = cache_dir(config) / f"assets-{key}.pkl"
    if use_cache and path.is_file():
        assets = read_assets(path, key, config)
        if assets is not None:  # else a stale or broken file: rebuilt below
            _MEMORY[key] = assets
            return assets
    from ..planning import build_task_graph
    from ..slicing.plan_slicer import slice_chunks

    plan = _make_plan(config, use_cache) if plan is None else plan
    if toolpaths is None:
        toolpaths = slice_chunks(plan, config.slicer)  # as `aerial-print slice` does, auto mode included
    missing = sorted({c.id for c in plan.chunks} - set(toolpaths))
    if missing:
        raise ValueError(f"no toolpath for chunks {missing} of the plan")
    if graph is None:
        graph = build_task_graph(plan, config, toolpaths)
    dt, _, _ = rates(config)
    tracks = TrackStore(toolpaths, config, dt, cache_dir(config) / "tracks" if use_cache else None)
    assets = WorldAssets(plan, dict(toolpaths), graph, tracks, key)
    if use_cache:
        _MEMORY[key] = assets
        _write(path, assets)
        _prune(path.parent)
    return assets


STALE_TMP_S = 3600.0  #: a write's temporary file older than this was left by an interrupted writer


def _prune(folder: Path, keep: int = CACHE_KEEP) -> None:
    """Delete all but the ``keep`` most recently used asset files, and the temporary files of writes
    interrupted over an hour ago (a writer's own is renamed within seconds)."""
    try:
        files = sorted(folder.glob("assets-*.pkl"), key=lambda f: f.stat().st_mtime, reverse=True)
        for f in files[keep:]:
            f.unlink(missing_ok=True)
        now = time.time()
        for f in folder.glob("assets-*.pkl.*.tmp"):
            if now - f.stat().st_mtime > STALE_TMP_S:
                f.unlink(missing_ok=True)
    except OSError:
        pass


def load_plan_dir(directory: str | Path, config: Config) -> tuple[ChunkPlan, dict[int, Toolpath] | None,
                                                                    TaskGraph | None]:
    """A plan folder: ``plan.json`` with its chunks, and the G-code and schedule when present."""
    from ..geometry import load_plan
    from ..slicing import read_gcode

    root = Path(directory)
    plan = load_plan(root)
    gdir = root / "gcode"
    toolpaths = None
    if gdir.is_dir():
        files = {c.id: gdir / f"chunk_{c.id}.gcode" for c in plan.chunks}
        if all(f.is_file() for f in files.values()):
            toolpaths = {cid: read_gcode(f) for cid, f in files.items()}
    graph = None
    sched = root / "schedule.json"
    if sched.is_file():
        g = TaskGraph.from_json(json.loads(sched.read_text()))
        if g.n_uavs == config.fleet.count and {t.id for t in g.tasks} == {c.id for c in plan.chunks}:
            graph = g
    return plan, toolpaths, graph


__all__ = ["WorldAssets", "assets_key", "build_assets", "cache_dir", "content_key", "load_plan_dir",
           "pipeline_settings", "plan_digest"]
