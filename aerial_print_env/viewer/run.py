"""A run folder read into what the viewer shows: chunks, cut planes, toolpaths, schedule, beads, poses.

A folder may hold any part of the pipeline's output: a plan folder (``plan.json`` with ``chunks/``,
and ``gcode/``, ``schedule.json`` once sliced and scheduled), a fleet print's folder
(``aerial-print simulate`` output: ``beads.ply``, ``poses.npz``, ``metrics.json``; its plan is the
folder above it), or the demo's folder (``plan/`` and ``print_<controller>/`` inside). Whatever is
found is loaded; a folder with none of these is a :class:`ViewerInputError`, and a damaged file
(a truncated ``beads.ply``) the reader's own error naming the file.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

from .recording import POSE_FILE, Poses, load_poses

EXPECTED = ("plan.json", "gcode/chunk_<id>.gcode", "schedule.json", "beads.ply", POSE_FILE)


class ViewerInputError(ValueError):
    """A folder the viewer cannot show (it says what it looked for and where)."""


@dataclass
class RunData:
    """Everything found in one run folder; absent parts are empty or None."""

    root: Path
    plan_dir: Path | None = None
    print_dir: Path | None = None
    other_prints: list[Path] = field(default_factory=list)
    chunks: dict[int, trimesh.Trimesh] = field(default_factory=dict)  # print order
    chunk_uav: dict[int, int] = field(default_factory=dict)
    planes: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)  # (point, unit normal), unique
    toolpaths: dict = field(default_factory=dict)  # chunk id -> slicing.Toolpath
    schedule: object | None = None  # planning.TaskGraph
    beads: dict[str, np.ndarray] | None = None  # sim.deposition.read_beads_ply, plus "deviation_mm"
    poses: Poses | None = None

    @property
    def end_time(self) -> float:
        """The last moment worth a time slider: the recording, the beads or the schedule, s."""
        ends = [0.0]
        if self.poses is not None and len(self.poses.time):
            ends.append(float(self.poses.time[-1]))
        if self.beads is not None and len(self.beads["time"]):
            ends.append(float(self.beads["time"].max()))
        if self.schedule is not None and self.poses is None and self.beads is None:
            ends.append(float(self.schedule.makespan_s))
        return max(ends)

    def bounds(self, fleet: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Corners of a box around what is shown (m); ``fleet`` False: around the part alone."""
        pts = [m.bounds for m in self.chunks.values()]
        if self.beads is not None and len(self.beads["centre"]):
            pts.append(np.array([self.beads["centre"].min(0), self.beads["centre"].max(0)]))
        for tp in self.toolpaths.values():
            if len(tp):
                pts.append(np.array([tp.start.min(0), tp.start.max(0)]))
        if fleet and self.poses is not None and len(self.poses.time):
            xyz = self.poses.position.reshape(-1, 3)
            pts.append(np.array([xyz.min(0), xyz.max(0)]))
        if not pts:
            return np.full(3, -0.5), np.full(3, 0.5)
        allp = np.concatenate(pts)
        return allp.min(0), allp.max(0)

    def chunk_state(self, t: float) -> dict[int, str]:
        """Each chunk at time ``t``: ``done``, ``printing`` or ``waiting`` (from the fleet print's
        recorded intervals, else the schedule's planned ones)."""
        ids = list(self.chunks) or sorted(self.toolpaths)
        start: dict[int, float] = {}
        end: dict[int, float] = {}
        if self.poses is not None and len(self.poses.chunk_id):
            start = dict(zip(self.poses.chunk_id.tolist(), self.poses.chunk_start.tolist()))
            end = dict(zip(self.poses.chunk_id.tolist(), self.poses.chunk_end.tolist()))
        elif self.schedule is not None:
            start, end = self.schedule.start_s, self.schedule.end_s
        out = {}
        for cid in ids:
            s, e = start.get(cid, np.nan), end.get(cid, np.nan)
            out[cid] = "done" if e <= t else "printing" if s <= t else "waiting"
        return out


def _first_with(candidates: list[Path], name: str) -> Path | None:
    return next((c for c in candidates if (c / name).is_file()), None)


def find_dirs(root: Path, print_name: str | None = None) -> tuple[Path | None, Path | None, list[Path]]:
    """The plan folder, the fleet-print folder and the other fleet prints found from ``root``."""
    plan_dir = _first_with([root, root / "plan", root.parent], "plan.json")
    if (root / "beads.ply").is_file() or (root / POSE_FILE).is_file():
        return plan_dir, root, []
    prints = sorted(p for p in root.iterdir() if p.is_dir() and ((p / "beads.ply").is_file()
                                                                  or (p / POSE_FILE).is_file()))
    if print_name is not None:
        chosen = [p for p in prints if p.name == print_name]
        if not chosen:
            raise ViewerInputError(f"no fleet print {print_name!r} in {root} (found: "
                                   f"{', '.join(p.name for p in prints) or 'none'})")
        return plan_dir, chosen[0], [p for p in prints if p != chosen[0]]
    return plan_dir, (prints[0] if prints else None), prints[1:]


def load_run(path: str | Path, print_name: str | None = None, max_beads: int = 200_000) -> RunData:
    """Read whatever of the pipeline's output ``path`` holds (see the module docstring)."""
    root = Path(path)
    if not root.is_dir():
        raise ViewerInputError(f"{root} is not a folder")
    plan_dir, print_dir, others = find_dirs(root, print_name)
    base = plan_dir or root
    gdir = base / "gcode"
    gfiles = sorted(gdir.glob("chunk_*.gcode")) if gdir.is_dir() else []
    if plan_dir is None and print_dir is None and not gfiles and not (base / "schedule.json").is_file():
        raise ViewerInputError(f"nothing to show in {root}: it holds none of {', '.join(EXPECTED)} (nor a plan/ or"
                               " print folder with them); make some with 'aerial-print chunk', 'slice', 'plan'"
                               " or 'simulate'")
    run = RunData(root=root, plan_dir=plan_dir, print_dir=print_dir, other_prints=others)
    if plan_dir is not None:
        _load_plan(run, plan_dir)
    if gfiles:
        from ..slicing import read_gcode

        for f in gfiles:
            m = re.fullmatch(r"chunk_(\d+)\.gcode", f.name)
            if m:
                run.toolpaths[int(m.group(1))] = read_gcode(f)
    if (base / "schedule.json").is_file():
        from ..planning.taskgraph import TaskGraph

        try:
            run.schedule = TaskGraph.from_json(json.loads((base / "schedule.json").read_text()))
        except (json.JSONDecodeError, KeyError, TypeError) as exc:
            raise ViewerInputError(f"{base / 'schedule.json'}: not a schedule ({exc})") from None
    if print_dir is not None:
        _load_print(run, print_dir, max_beads)
    return run


def _load_plan(run: RunData, plan_dir: Path) -> None:
    from ..geometry import load_plan

    try:
        plan = load_plan(plan_dir)
    except (KeyError, json.JSONDecodeError, OSError) as exc:
        raise ViewerInputError(f"{plan_dir / 'plan.json'}: cannot read the plan ({type(exc).__name__}: {exc})") \
            from None
    seen: list[tuple[np.ndarray, float]] = []
    for c in plan.chunks:
        run.chunks[c.id] = c.mesh
        run.chunk_uav[c.id] = c.uav
        for plane, _ in c.bounds:
            n = plane.n / np.linalg.norm(plane.n)
            d = float(n @ plane.p)
            if not any((abs(n @ m - 1) < 1e-6 and abs(d - e) < 1e-6) or (abs(n @ m + 1) < 1e-6 and abs(d + e) < 1e-6)
                       for m, e in seen):
                seen.append((n, d))
                run.planes.append((plane.p, n))


def _load_print(run: RunData, print_dir: Path, max_beads: int) -> None:
    from ..sim.deposition import read_beads_ply

    if (print_dir / POSE_FILE).is_file():
        run.poses = load_poses(print_dir / POSE_FILE)
    if not (print_dir / "beads.ply").is_file():
        return
    beads = read_beads_ply(print_dir / "beads.ply")
    m = len(beads["time"])
    dev = np.full(m, np.nan)
    if run.poses is not None and len(run.poses.bead_deviation_mm) == m:
        dev = run.poses.bead_deviation_mm.astype(float)
    elif run.toolpaths and m:
        from ..config.slicer import SlicerConfig
        from ..sim.metrics import PathDistance, bead_deviations

        width = run.poses.bead_width if run.poses is not None else SlicerConfig().bead_width
        present = set(beads["chunk"].tolist())
        paths = {cid: PathDistance(tp, width) for cid, tp in run.toolpaths.items()
                 if cid in present and tp.extruding.any()}
        dev = 1000.0 * bead_deviations(paths, beads["centre"], beads["chunk"], beads["ref"])
    beads["deviation_mm"] = dev
    beads["index"] = np.arange(m)
    if m > max_beads:  # every k-th bead: the browser draws a few hundred thousand points at most
        keep = np.linspace(0, m - 1, max_beads).astype(np.int64)
        beads = {k: v[keep] for k, v in beads.items()}
    order = np.argsort(beads["time"], kind="stable")
    run.beads = {k: v[order] for k, v in beads.items()}
