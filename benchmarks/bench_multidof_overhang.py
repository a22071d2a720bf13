"""Benchmark of multi-DoF printing: unsupported overhang and staircase error per built-in and slicer mode.

For each built-in (dome, arch, bridge by default), chunk it with its packaged config (``configs/<name>.yaml``:
fleet and search) and analyse every chunk with :func:`aerial_print_env.geometry.overhang.plan_builds`
(each chunk supported by the ground, its base cut and the chunks printed before it) for the slicer
modes planar, base-parallel and auto (overhang limit 45 deg, layer height 6 mm, auto's cones up to
the plan's phi_max). Printed per built-in and mode: the unsupported overhang area summed over the
chunks (cm^2, and as a share of the whole mesh's overhang for horizontal layers, the figure without
chunking), the staircase error (area-weighted mean cusp height over the finished surface, mm),
the largest build tilt, how many chunks are built off vertical, and the analysis time. The row
``auto<=40`` caps the cones at 40 deg: with phi_max equal to the 45 deg overhang limit, a 45 deg
tilt puts a flat ceiling exactly at the limit (printable by the definition, a knife edge in
practice). With ``--slice`` every chunk is also sliced in auto mode (wall time, and the material
against the chunk volume).

    python benchmarks/bench_multidof_overhang.py [--builtins dome arch bridge] [--slice]
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace

import numpy as np

from aerial_print_env.config import load_config
from aerial_print_env.config.fleet import LITRE
from aerial_print_env.geometry import builtin_mesh, chunk_mesh
from aerial_print_env.geometry.overhang import plan_builds, unsupported_overhang_area
from aerial_print_env.geometry.plan import Chunk, ChunkPlan
from aerial_print_env.slicing import slice_chunk

MODES = ("planar", "base-parallel", "auto", "auto<=40")  # auto<=40: auto with the cones' tilt capped at 40 deg


def _staircase(plan: ChunkPlan, builds: dict) -> float:
    """Plan-wide staircase error: the chunks' mean cusp heights weighted by their finished, non-overhanging surface."""
    from aerial_print_env.geometry.overhang import exposed_mask, overhang_mask, supported_area

    num = den = 0.0
    ordered = sorted(plan.chunks, key=lambda c: c.order)
    for i, c in enumerate(ordered):
        b = builds[c.id]
        free = np.clip(c.mesh.area_faces - supported_area(c, ordered[:i]), 0.0, None)
        keep = exposed_mask(c) & ~overhang_mask(c.mesh.face_normals, np.array(b.chosen.direction),
                                               np.radians(b.overhang_limit_deg))
        w = float(free[keep].sum())
        num += w * b.chosen.staircase_m
        den += w
    return num / den if den > 0 else 0.0


def run(name: str, do_slice: bool) -> list[str]:
    config = load_config(name)
    mesh = builtin_mesh(name)
    t0 = time.perf_counter()
    plan = chunk_mesh(mesh, config)
    t_chunk = time.perf_counter() - t0
    whole = unsupported_overhang_area(Chunk(id=0, mesh=mesh, volume_m3=float(mesh.volume), order=0))
    lines = [f"{name}: {len(plan.chunks)} chunks ({config.fleet.count} x {config.fleet.capacity_l[0]:g} L,"
             f" chunked in {t_chunk:.2f} s), phi_max {np.degrees(plan.phi_max):.1f} deg;"
             f" whole mesh, horizontal layers: {whole * 1e4:.1f} cm^2 of overhang"]
    lines.append(f"  {'mode':<14} {'overhang [cm2]':>14} {'of whole':>8} {'stair [mm]':>10} {'max tilt':>8}"
                 f" {'tilted':>6} {'time [s]':>8}")
    for mode in MODES:
        cfg = replace(config.slicer, mode=mode.split("<")[0], auto_max_tilt_deg=40.0 if "<" in mode else 0.0)
        t0 = time.perf_counter()
        builds = plan_builds(plan, cfg)
        dt = time.perf_counter() - t0
        over = sum(b.chosen.overhang_m2 for b in builds.values())
        tilts = [b.chosen.tilt_deg for b in builds.values()]
        tilted = sum(t > 1e-6 for t in tilts)
        share = f"{over / whole:.1%}" if whole > 0 else "-"
        lines.append(f"  {mode:<14} {over * 1e4:>14.1f} {share:>8} {_staircase(plan, builds) * 1e3:>10.3f}"
                     f" {max(tilts):>8.1f} {tilted:>6} {dt:>8.2f}")
        if mode == "auto":
            chosen = ", ".join(f"{c}: {b.chosen.name}" for c, b in builds.items())
            lines.append(f"    auto per chunk: {chosen}")
            if do_slice:
                t0 = time.perf_counter()
                material = 0.0
                for c in plan.chunks:
                    tp = slice_chunk(c, cfg, direction=np.array(builds[c.id].chosen.direction))
                    material += tp.total_volume
                lines.append(f"    sliced along them in {time.perf_counter() - t0:.2f} s: material"
                             f" {material / LITRE:.3f} L for {plan.volumes_m3.sum() / LITRE:.3f} L of chunks")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--builtins", nargs="+", default=["dome", "arch", "bridge"])
    ap.add_argument("--slice", action="store_true", help="also slice every chunk in auto mode")
    args = ap.parse_args()
    print(f"# bench_multidof_overhang: overhang limit 45 deg, layer height 6 mm; {os.cpu_count()} CPUs")
    for name in args.builtins:
        print("\n".join(run(name, args.slice)))


if __name__ == "__main__":
    main()
