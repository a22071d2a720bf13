"""``aerial-print plan``: chunk a mesh (as ``aerial-print chunk``), then schedule the chunks on the fleet."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable

if TYPE_CHECKING:
    import trimesh

    from ..config import Config
    from ..geometry.plan import ChunkPlan
    from ..planning import TaskGraph
    from ..slicing.toolpath import Toolpath

from .common import add_config_args, add_mesh_args, config_from_args


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``plan`` subcommand."""
    p = subparsers.add_parser("plan", help="chunk a mesh and schedule its chunks on the fleet (task graph, Gantt)",
                              description=__doc__)
    add_mesh_args(p)
    add_config_args(p)
    p.add_argument("--out", type=Path, required=True,
                   help="output folder: the chunker's files plus schedule.json, taskgraph.png, gantt.png")
    p.add_argument("--plan", type=Path, metavar="PLAN_DIR",
                   help="schedule the plan.json in this folder instead of chunking a mesh")
    p.add_argument("--mode", choices=("parallel", "sequential"), help="override schedule.mode")
    p.add_argument("--slice", action="store_true", help="slice the chunks (G-code) and schedule with G-code times")
    p.add_argument("--no-pictures", action="store_true", help="skip all PNGs")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=handler)


def _hours(seconds: float) -> str:
    return f"{seconds / 3600:.2f} h" if seconds >= 3 * 3600 else f"{seconds / 60:.1f} min"


def format_table(tg: "TaskGraph") -> str:
    """The schedule as a text table: chunk, UAV, print start and end, what it rests on."""
    lines = [f"{'chunk':>5}  {'UAV':>3}  {'start':>10}  {'end':>10}  {'material [L]':>12}  depends on"]
    for t, s in sorted(zip(tg.tasks, tg.schedule.slots), key=lambda ts: ts[1].start_s):
        deps = ", ".join(map(str, t.depends_on)) or "ground"
        lines.append(f"{t.id:>5}  {s.uav:>3}  {_hours(s.start_s):>10}  {_hours(s.end_s):>10}"
                     f"  {t.material_m3 * 1e3:>12.3f}  {deps}")
    lines.append(
        f"{tg.mode} makespan {_hours(tg.makespan_s)}, sequential {_hours(tg.sequential_makespan_s)}"
        f" ({tg.sequential_makespan_s / tg.makespan_s:.2f}x), lower bound {_hours(tg.lower_bound_s)};"
        f" {len(tg.edges)} rests-on edges, {len(tg.conflicts)} pairs closer than {tg.separation.distance:.2f} m"
        f" ({tg.durations} print times)"
    )
    from ..planning.occupancy import occupancy

    occ = occupancy(tg.schedule)
    lines.append(occ.summary(occ.most))
    return "\n".join(lines)


@dataclass(frozen=True)
class PlanRun:
    """What one ``aerial-print plan`` run made: the plan (as read back from ``plan.json``), the G-code
    toolpaths when sliced (chunk id -> Toolpath, else None), the task graph and the files written."""

    plan: "ChunkPlan"
    toolpaths: "dict[int, Toolpath] | None"
    taskgraph: "TaskGraph"
    written: list[Path]


def run_plan(config: "Config", out: Path, *, mesh: "trimesh.Trimesh | None" = None, plan_dir: Path | None = None,
             slice_gcode: bool = False, mode: str | None = None, pictures: bool = True,
             progress: bool = False, echo: Callable[[str], None] | None = None) -> PlanRun:
    """Chunk ``mesh`` (or load the plan in ``plan_dir``), optionally slice it, schedule it on the fleet
    and write ``schedule.json`` (and the PNGs) to ``out``.

    This is the whole of ``aerial-print plan`` short of parsing its options, so that the benchmarks
    call the very code the CLI runs: the chunked plan is written and read back (``plan.json``) before it
    is sliced and scheduled, and print times come from the G-code when ``slice_gcode``, else from the
    material. ``echo`` receives the chunker's table and file list, as the CLI prints them.
    """
    from ..geometry.plan_io import load_plan
    from ..planning import build_task_graph
    from ..planning.render import render_gantt, render_taskgraph
    from .chunk import chunk_to, format_table as chunk_table

    written: list[Path] = []
    if plan_dir is not None:
        plan = load_plan(plan_dir)
        out.mkdir(parents=True, exist_ok=True)
    else:
        if mesh is None:
            raise ValueError("run_plan needs a mesh to chunk or a plan_dir to load")
        chunked, files = chunk_to(mesh, config, out, pictures=pictures, progress=progress)
        if echo is not None:
            echo(chunk_table(chunked))
            echo("wrote " + ", ".join(str(w) for w in files))
        plan = load_plan(out)
    toolpaths = None
    if slice_gcode:
        from ..slicing import read_gcode, slice_plan

        gcode = slice_plan(plan, config.slicer, out, preview=pictures, progress=progress)
        toolpaths = {cid: read_gcode(path) for cid, path in gcode.items()}
    tg = build_task_graph(plan, config, toolpaths, mode=mode, progress=progress)
    written.append(tg.save(out / "schedule.json"))
    if pictures:
        written += [render_taskgraph(tg, out / "taskgraph.png"), render_gantt(tg, out / "gantt.png")]
    return PlanRun(plan, toolpaths, tg, written)


def handler(args: argparse.Namespace) -> int:
    """Chunk (or load a plan), optionally slice, schedule, write schedule.json and the pictures."""
    from .common import mesh_from_args

    config = config_from_args(args)
    mesh = None if args.plan is not None else mesh_from_args(args, config)
    run = run_plan(config, args.out, mesh=mesh, plan_dir=args.plan, slice_gcode=args.slice, mode=args.mode,
                   pictures=not args.no_pictures, progress=not args.quiet, echo=print)
    print(format_table(run.taskgraph))
    if run.toolpaths:  # the UAVs' rotors against the material printed before them (planning.clearance)
        from ..planning.clearance import extruding_points, rotor_clearance

        clr = rotor_clearance(extruding_points(run.toolpaths), config.fleet)
        print(clr.summary({s.chunk_id: s.start_s for s in run.taskgraph.schedule.slots}, config.fleet.uav.rotor_radius))
    print("wrote " + ", ".join(str(w) for w in run.written))
    return 0
