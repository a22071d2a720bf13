"""``aerial-print slice``: slice every chunk of a plan into G-code and write layer previews."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from ..config import load_config

if TYPE_CHECKING:
    from ..slicing import ChunkSlice


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``slice`` subcommand."""
    p = subparsers.add_parser("slice", help="slice a plan's chunks into G-code (PLAN_DIR/gcode/)",
                              description=__doc__)
    p.add_argument("plan_dir", type=Path, metavar="PLAN_DIR", help="folder with plan.json (from aerial-print chunk)")
    p.add_argument("--config", type=Path, help="YAML config whose 'slicer' section is used; defaults otherwise")
    p.add_argument("--mode", choices=("planar", "base-parallel", "auto"),
                   help="override slicer.mode (auto: per chunk the build direction with the least overhang)")
    p.add_argument("--backend", choices=("builtin", "cura"), help="override slicer.backend")
    p.add_argument("--no-preview", action="store_true", help="skip the layers_<id>.png previews")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=handler)


def format_table(rows: "list[ChunkSlice]") -> str:
    """Per chunk: layers, extruded path, walls, material (litres) against the chunk's volume, and the build
    direction with its unsupported overhang (cm^2) and staircase error (mean cusp height, mm)."""
    lines = [f"{'chunk':>5}  {'layers':>6}  {'path [m]':>9}  {'walls [m]':>9}  {'material [L]':>12}  {'chunk [L]':>9}"
             f"  {'overhang [cm2]':>14}  {'stair [mm]':>10}  build"]
    for r in rows:
        lines.append(f"{r.chunk:>5}  {r.layers:>6}  {r.path_m:>9.2f}  {r.wall_m:>9.2f}  {r.material_l:>12.3f}"
                     f"  {r.chunk_volume_l:>9.3f}  {r.overhang_m2 * 1e4:>14.2f}  {r.staircase_m * 1e3:>10.3f}"
                     f"  {r.build}")
    total = sum(r.overhang_m2 for r in rows)
    lines.append(f"unsupported overhang in all: {total * 1e4:.2f} cm^2")
    return "\n".join(lines)


def handler(args: argparse.Namespace) -> int:
    """Load the plan, slice it with the config's slicer settings, print a table of the chunks."""
    import json

    from ..geometry.plan_io import load_plan
    from ..slicing import ChunkSlice, slice_plan

    cfg = load_config(args.config).slicer
    if args.mode:
        cfg = replace(cfg, mode=args.mode)
    if args.backend:
        cfg = replace(cfg, backend=args.backend)
    plan = load_plan(args.plan_dir)
    written = slice_plan(plan, cfg, args.plan_dir, preview=not args.no_preview, progress=not args.quiet)
    summary = json.loads((args.plan_dir / "gcode" / "summary.json").read_text())
    print(format_table([ChunkSlice(**r) for r in summary["chunks"]]))
    print(f"wrote {len(written)} G-code files to {args.plan_dir / 'gcode'}"
          + ("" if args.no_preview else f" and layers_<id>.png to {args.plan_dir}"))
    return 0
