"""Benchmark of the slicer on the dome plan: per chunk layers, path, walls, material, wall time.

Builds the dome plan with the chunker (``aerial_print_env.geometry.chunk_mesh``, default config) or
loads one (``--plan DIR``), slices every chunk with the built-in slicer (best of ``--repeat`` runs)
and, where CuraEngine and its definitions are installed, with CuraEngine on the same settings,
side by side with the time ratio and the wall-length difference. Targets: whole plan within 1 s
on 2 cores; wall path within 2% of CuraEngine's on the layers both print.

    python benchmarks/bench_slicer.py [--plan DIR] [--cura-definitions DIR] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import resource
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from aerial_print_env.config import Config
from aerial_print_env.config.fleet import LITRE
from aerial_print_env.geometry import builtin_mesh, chunk_mesh, load_plan
from aerial_print_env.slicing import MoveType, Toolpath, cura_available, gcode_lines, slice_chunk

DEFINITION_DIRS = ("/usr/share/cura/resources/definitions", "/opt/cura/definitions")


def _walls(tp: Toolpath, layers: int | None = None) -> float:
    on = np.isin(tp.kind, (MoveType.WALL_OUTER, MoveType.WALL_INNER))
    if layers is not None:
        on &= tp.layer < layers
    return float(tp.length[on].sum())


def _cpu() -> float:
    """CPU seconds of this process and its finished children (CuraEngine), less sensitive to a busy machine."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _timed(fn, repeat: int):
    """Best wall time of ``repeat`` runs, and the CPU time of that run."""
    best, cpu, out = float("inf"), float("inf"), None
    for _ in range(repeat):
        c, t = _cpu(), time.perf_counter()
        out = fn()
        wall = time.perf_counter() - t
        if wall < best:
            best, cpu = wall, _cpu() - c
    return out, best, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plan", type=Path, help="a saved plan folder (default: chunk the built-in dome now)")
    ap.add_argument("--cura-definitions", default=os.environ.get("AERIAL_PRINT_CURA_DEFINITIONS", ""))
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    config = Config()
    if args.plan:
        plan = load_plan(args.plan)
        print(f"plan: {args.plan} ({len(plan.chunks)} chunks)")
    else:
        t = time.perf_counter()
        plan = chunk_mesh(builtin_mesh("dome"), config)
        print(f"plan: built-in dome chunked by chunk_mesh in {time.perf_counter() - t:.1f} s"
              f" ({len(plan.chunks)} chunks; not part of the slicing time)")
    defs = args.cura_definitions or next((d for d in DEFINITION_DIRS if Path(d, "fdmprinter.def.json").is_file()), "")
    cfg = replace(config.slicer, cura_definitions=defs)
    cura_cfg = replace(cfg, backend="cura")
    have_cura = cura_available(cura_cfg)
    engine = "yes, " + defs if have_cura else "not installed"
    print(f"slicer: layer {cfg.layer_height * 1e3:g} mm, bead {cfg.bead_width * 1e3:g} mm, {cfg.walls} walls,"
          f" infill {cfg.infill_density:.0%} {cfg.infill_pattern}; CuraEngine: {engine}")
    print(f"machine: {os.cpu_count()} cores (shared with other work: timings are inflated),"
          f" best of {args.repeat} runs\n")

    head = (f"{'chunk':>5} {'layers':>6} {'path [m]':>9} {'walls [m]':>9} {'material [L]':>12} {'chunk [L]':>9}"
            f" {'time [s]':>8}")
    if have_cura:
        head += (f" | {'layers':>6} {'walls [m]':>9} {'d walls':>8} {'material [L]':>12} {'time [s]':>8}"
                 f" {'cura/ours':>9}")
    print(("" if not have_cura else " " * 63 + "| CuraEngine 4.13, same settings\n") + head)
    totals = np.zeros(6)
    cpu_ours = cpu_cura = 0.0
    worst_wall = 0.0
    for chunk in plan.chunks:
        tp, t_ours, c = _timed(lambda: slice_chunk(chunk, cfg), args.repeat)
        cpu_ours += c
        path = float(tp.length[tp.extruding].sum())
        row = (f"{chunk.id:>5} {tp.n_layers:>6} {path:>9.2f} {_walls(tp):>9.2f} {tp.total_volume / LITRE:>12.3f}"
               f" {chunk.mesh.volume / LITRE:>9.3f} {t_ours:>8.3f}")
        totals[:3] += (tp.n_layers, t_ours, tp.total_volume / LITRE)
        if have_cura:
            cura, t_cura, c = _timed(lambda: slice_chunk(chunk, cura_cfg), 1)
            cpu_cura += c
            common = min(cura.n_layers, tp.n_layers)
            d_wall = _walls(cura, common) / _walls(tp, common) - 1
            worst_wall = max(worst_wall, abs(d_wall))
            row += (f" | {cura.n_layers:>6} {_walls(cura):>9.2f} {d_wall:>+8.2%} {cura.total_volume / LITRE:>12.3f}"
                    f" {t_cura:>8.3f} {t_cura / t_ours:>9.1f}")
            totals[3:] += (cura.n_layers, t_cura, cura.total_volume / LITRE)
        print(row)
    line = (f"{'all':>5} {int(totals[0]):>6} {'':>9} {'':>9} {totals[2]:>12.3f} {plan.mesh_volume_m3 / LITRE:>9.3f}"
            f" {totals[1]:>8.3f}")
    if have_cura:
        line += (f" | {int(totals[3]):>6} {'':>9} {'':>8} {totals[5]:>12.3f} {totals[4]:>8.3f}"
                 f" {totals[4] / totals[1]:>9.1f}")
    print(line)
    print(f"\nwhole plan, built-in planar: {totals[1]:.3f} s wall, {cpu_ours:.3f} s CPU (target < 1 s on 2 cores)"
          + (f"; CuraEngine {totals[4]:.3f} s wall, {cpu_cura:.3f} s CPU" if have_cura else ""))
    if have_cura:
        print(f"worst wall-length difference to CuraEngine on the layers both print: {worst_wall:.2%} (target < 2%)")
    bp = replace(cfg, mode="base-parallel")
    paths, t_bp, _ = _timed(lambda: [slice_chunk(c, bp) for c in plan.chunks], args.repeat)
    print(f"whole plan, built-in base-parallel: {t_bp:.3f} s, {sum(p.n_layers for p in paths)} layers,"
          f" {sum(p.total_volume for p in paths) / LITRE:.3f} L")
    tps = [slice_chunk(c, cfg) for c in plan.chunks]
    lines, t_write, _ = _timed(lambda: [gcode_lines(tp) for tp in tps], args.repeat)
    print(f"G-code text of the whole plan: {sum(len(x) for x in lines)} lines in {t_write:.3f} s")


if __name__ == "__main__":
    main()
