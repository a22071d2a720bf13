"""``aerial-print fly``: fly one chunk of a plan with one UAV in MuJoCo and score the nozzle.

With ``--arm actuated`` (or ``fleet.arm.mode: actuated``) the arm's joint and the UAV's yaw follow
the tool axis of the chunk's G-code (``;TOOL_AXIS:`` of base-parallel and auto layers); the
scores include the tool-axis error."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``fly`` subcommand."""
    p = subparsers.add_parser("fly", help="fly one chunk's G-code with one UAV (track.json, track.png, error.png)",
                              description=__doc__)
    p.add_argument("plan_dir", type=Path, metavar="PLAN_DIR", help="folder with plan.json (from aerial-print chunk)")
    p.add_argument("--chunk", type=int, required=True, metavar="ID", help="chunk id to fly")
    p.add_argument("--arm", choices=("rigid", "passive", "actuated"), help="arm mode (default: the config's)")
    p.add_argument("--speed", type=float, metavar="M_PER_S", help="print speed, m/s (default: the G-code's feed)")
    p.add_argument("--layers", metavar="A:B", help="fly only layers A..B-1 of the chunk (default: all)")
    p.add_argument("--inversion", choices=("stable", "quasi-static"), default="stable",
                   help="how the body reference is derived from the nozzle's (see flight.kinematics)")
    p.add_argument("--config", type=Path, help="YAML config (fleet, flight, slicer sections); defaults otherwise")
    p.add_argument("--out", type=Path, help="output folder (default: PLAN_DIR/fly_<ID>)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=handler)


def _layer_range(text: str | None, toolpath):  # noqa: ANN001, ANN202
    if not text:
        return toolpath
    try:
        a, b = (int(x) if x else None for x in text.split(":"))
    except ValueError as exc:
        raise ValueError(f"--layers must look like A:B (layer numbers), got {text!r}") from exc
    lo = toolpath.layer.min() if a is None else a
    hi = toolpath.layer.max() + 1 if b is None else b
    sub = toolpath.select((toolpath.layer >= lo) & (toolpath.layer < hi))
    if not sub.extruding.any():
        raise ValueError(f"--layers {text!r} selects no extrusion (the chunk has layers "
                         f"{int(toolpath.layer.min())}..{int(toolpath.layer.max())})")
    return sub


def load_chunk_toolpath(plan_dir: Path, chunk_id: int, config):  # noqa: ANN001, ANN201
    """The chunk's toolpath from PLAN_DIR/gcode/chunk_<id>.gcode, slicing (and writing) it first
    when there is no G-code yet. Returns (plan, chunk, toolpath, how)."""
    from ..geometry.plan_io import load_plan
    from ..slicing import read_gcode, slice_chunk, write_gcode
    from ..slicing.plan_slicer import gcode_header

    plan = load_plan(plan_dir)
    try:
        chunk = plan.chunk(chunk_id)
    except KeyError as exc:
        raise ValueError(exc.args[0]) from None
    gcode = plan_dir / "gcode" / f"chunk_{chunk_id}.gcode"
    if gcode.is_file():
        return plan, chunk, read_gcode(gcode), f"read {gcode}"
    import numpy as np

    from ..geometry.overhang import plan_builds

    build = plan_builds(plan, config.slicer)[chunk_id]  # supported by the chunks before it, as slice_plan does
    direction = np.asarray(build.chosen.direction) if config.slicer.mode == "auto" else None
    tp = slice_chunk(chunk, config.slicer, direction=direction)
    write_gcode(tp, gcode, header=gcode_header(chunk, config.slicer, tp, build))
    return plan, chunk, tp, f"sliced chunk {chunk_id} and wrote {gcode}"


def handler(args: argparse.Namespace) -> int:
    """Load (or slice) the chunk, fly it, write the figures and pictures."""
    from ..config import load_config
    from ..sim.track_plots import plot_error, plot_track
    from ..sim.runner import fly_toolpath

    if args.speed is not None and not args.speed > 0:
        raise ValueError(f"--speed must be a positive number of m/s, got {args.speed}")
    config = load_config(args.config)
    plan, chunk, toolpath, how = load_chunk_toolpath(args.plan_dir, args.chunk, config)
    print(how)
    toolpath = _layer_range(args.layers, toolpath)
    fleet = config.fleet
    uav = chunk.uav if 0 <= chunk.uav < fleet.count else 0
    pad = fleet.pad_positions()[uav]
    if args.arm:
        fleet = replace(fleet, arm=replace(fleet.arm, mode=args.arm))
    out = args.out or args.plan_dir / f"fly_{args.chunk}"
    out.mkdir(parents=True, exist_ok=True)
    res = fly_toolpath(toolpath, fleet, config.flight, speed=args.speed, pad=pad, inversion=args.inversion,
                       travel_speed=config.slicer.travel_speed, progress=not args.quiet, chunk=args.chunk)
    summary = {"chunk": args.chunk, "uav": uav, "layers": int(toolpath.n_layers), **res.summary()}
    (out / "track.json").write_text(json.dumps(summary, indent=1))
    plot_track(res, out / "track.png")
    plot_error(res, out / "error.png")
    print(f"chunk {args.chunk} ({toolpath.n_layers} layers, {res.arm_mode} arm): nozzle error while extruding "
          f"RMS {res.rms_mm:.2f} mm, p95 {res.p95_mm:.2f} mm, max {res.max_mm:.2f} mm; tool axis "
          f"RMS {res.axis_rms_deg:.2f} deg, max {res.axis_max_deg:.2f} deg; "
          f"{res.sim_seconds:.1f} s simulated in {res.wall_seconds:.1f} s ({res.realtime_factor:.0f}x real time)")
    if res.failure:
        print(f"warning: {res.failure}")
    print(f"wrote {out / 'track.json'}, {out / 'track.png'}, {out / 'error.png'}")
    return 0 if not res.failure or res.failure == "interrupted" else 1
