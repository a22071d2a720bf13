"""Writing and reading a chunk plan: ``plan.json`` plus one STL per chunk in ``chunks/``.

The JSON holds every number of the plan (volumes in m^3, capacities in m^3, planes as normal and
point, the BSP tree) so a later stage can start from it without the chunker; the STLs hold the
chunks' closed meshes (binary STL, so vertex coordinates are stored in single precision).

A chunk's entry may hold ``build``: the overhang analysis and build direction of the slicer mode
(see :mod:`aerial_print_env.geometry.overhang`), written by ``aerial-print chunk`` and refreshed
by each slicing; files without it (older plans) read back with ``Chunk.build`` None.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping

import trimesh

from .plan import BSPNode, BuildChoice, Chunk, ChunkPlan, Plane

__all__ = ["save_plan", "load_plan", "update_builds", "PLAN_FORMAT"]

PLAN_FORMAT = "aerial-print-env/chunk-plan"
PLAN_VERSION = 1


def _tree_json(node: BSPNode, counter: list[int]) -> dict[str, Any]:
    nid = counter[0]
    counter[0] += 1
    if node.is_leaf:
        return {"id": nid, "chunk": node.chunk_id}
    return {
        "id": nid,
        "plane": node.plane.to_json(),  # type: ignore[union-attr]
        "negative": [_tree_json(c, counter) for c in node.negative],
        "positive": [_tree_json(c, counter) for c in node.positive],
    }


def _tree_from_json(d: dict[str, Any]) -> BSPNode:
    if "chunk" in d:
        return BSPNode(chunk_id=int(d["chunk"]))
    return BSPNode(
        plane=Plane.from_json(d["plane"]),
        negative=tuple(_tree_from_json(c) for c in d["negative"]),
        positive=tuple(_tree_from_json(c) for c in d["positive"]),
    )


def plan_to_json(plan: ChunkPlan) -> dict[str, Any]:
    """The JSON-ready dict of a plan (STL paths relative to the plan's folder)."""
    chunks = []
    for c in plan.chunks:
        chunks.append(
            {
                "id": c.id,
                "volume_m3": float(c.volume_m3),
                "uav": int(c.uav),
                "order": int(c.order),
                "stl": f"chunks/chunk_{c.id}.stl",
                "base_plane": "ground" if c.base_plane is None else c.base_plane.to_json(),
                "on_ground": bool(c.on_ground),
                "bounds": [{**p.to_json(), "side": int(s)} for p, s in c.bounds],
                **({} if c.build is None else {"build": c.build.to_json()}),
            }
        )
    return {
        "format": PLAN_FORMAT,
        "version": PLAN_VERSION,
        "feasible": bool(plan.feasible),
        "cost": float(plan.cost),
        "cv": float(plan.cv),
        "mesh_volume_m3": float(plan.mesh_volume_m3),
        "fleet": [float(c) for c in plan.capacities_m3],
        "phi_max_rad": float(plan.phi_max),
        "seed": int(plan.seed),
        "tree": _tree_json(plan.tree, [0]),
        "chunks": chunks,
    }


def save_plan(plan: ChunkPlan, directory: str | Path) -> Path:
    """Write ``directory/plan.json`` and ``directory/chunks/chunk_<id>.stl``; returns the JSON's path."""
    out = Path(directory)
    (out / "chunks").mkdir(parents=True, exist_ok=True)
    data = plan_to_json(plan)
    for c, entry in zip(plan.chunks, data["chunks"]):
        c.mesh.export(out / entry["stl"], file_type="stl")
    return _write_json(out / "plan.json", data)


def _write_json(path: Path, data: dict[str, Any]) -> Path:
    tmp = path.with_suffix(".json.tmp")  # whole or absent, also on Ctrl-C
    tmp.write_text(json.dumps(data, indent=1))
    tmp.replace(path)
    return path


def _plan_json_path(directory: str | Path) -> Path:
    root = Path(directory)
    path = root / "plan.json" if root.is_dir() else root
    if not path.is_file():
        raise FileNotFoundError(f"no plan.json in {directory}")
    return path


def update_builds(directory: str | Path, builds: Mapping[int, BuildChoice]) -> Path:
    """Set the ``build`` entry of the chunks of an existing ``plan.json`` (by chunk id); STLs are untouched.

    Raises ValueError when the file's chunk ids differ from those of ``builds`` (another plan).
    """
    path = _plan_json_path(directory)
    data = json.loads(path.read_text())
    ids = {int(e["id"]) for e in data["chunks"]}
    if ids != set(builds):
        raise ValueError(f"{path} holds chunks {sorted(ids)}, the build choices are for {sorted(builds)}")
    for e in data["chunks"]:
        e["build"] = builds[int(e["id"])].to_json()
    return _write_json(path, data)


def load_plan(directory: str | Path) -> ChunkPlan:
    """Read a plan written by :func:`save_plan` back into the same objects."""
    path = _plan_json_path(directory)
    data = json.loads(path.read_text())
    if data.get("format") != PLAN_FORMAT:
        raise ValueError(f"{path} is not a chunk plan (format {data.get('format')!r}, expected {PLAN_FORMAT!r})")
    chunks = []
    for e in data["chunks"]:
        mesh = trimesh.load(path.parent / e["stl"], force="mesh", process=True)
        base = None if e["base_plane"] == "ground" else Plane.from_json(e["base_plane"])
        bounds = tuple((Plane.from_json(b), int(b["side"])) for b in e["bounds"])
        chunks.append(
            Chunk(
                id=int(e["id"]),
                mesh=mesh,
                volume_m3=float(e["volume_m3"]),
                order=int(e["order"]),
                uav=int(e["uav"]),
                base_plane=base,
                bounds=bounds,
                on_ground=bool(e.get("on_ground", False)),
                build=BuildChoice.from_json(e["build"]) if e.get("build") else None,
            )
        )
    chunks.sort(key=lambda c: c.order)
    return ChunkPlan(
        chunks=tuple(chunks),
        tree=_tree_from_json(data["tree"]),
        feasible=bool(data["feasible"]),
        cost=float(data["cost"]),
        cv=float(data["cv"]),
        mesh_volume_m3=float(data["mesh_volume_m3"]),
        capacities_m3=tuple(float(c) for c in data["fleet"]),
        phi_max=float(data["phi_max_rad"]),
        seed=int(data.get("seed", 0)),
    )
