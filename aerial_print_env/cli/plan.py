"""``aerial-print plan``: chunk a mesh (as ``aerial-print chunk``), then schedule the chunks on the fleet."""

from __future__ import annotations

import argparse
from pathlib import Path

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


def format_table(tg) -> str:  # noqa: ANN001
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
    return "\n".join(lines)


def handler(args: argparse.Namespace) -> int:
    """Chunk (or load a plan), optionally slice, schedule, write schedule.json and the pictures."""
    from ..geometry.plan_io import load_plan
    from ..planning import build_task_graph
    from ..planning.render import render_gantt, render_taskgraph
    from . import chunk

    config = config_from_args(args)
    if args.plan is not None:
        plan = load_plan(args.plan)
        args.out.mkdir(parents=True, exist_ok=True)
    else:
        status = chunk.handler(args)
        if status:
            return status
        plan = load_plan(args.out)
    toolpaths = None
    if args.slice:
        from ..slicing import read_gcode, slice_plan

        files = slice_plan(plan, config.slicer, args.out, preview=not args.no_pictures, progress=not args.quiet)
        toolpaths = {cid: read_gcode(path) for cid, path in files.items()}
    tg = build_task_graph(plan, config, toolpaths, mode=args.mode, progress=not args.quiet)
    written = [tg.save(args.out / "schedule.json")]
    if not args.no_pictures:
        written += [render_taskgraph(tg, args.out / "taskgraph.png"), render_gantt(tg, args.out / "gantt.png")]
    print(format_table(tg))
    print("wrote " + ", ".join(str(w) for w in written))
    return 0
