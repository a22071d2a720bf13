"""Benchmark of the chunker's multi-DoF overhang term (``search.weight_overhang``) on overhanging built-ins.

For each built-in (bridge and arch by default) with its packaged config (``configs/<name>.yaml``),
each cap on the auto mode's build tilt (``slicer.auto_max_tilt_deg``; 0: the plan's phi_max, 45 deg
with the default fleet: the wider the cones, the more overhang tilting alone removes) and each
weight of the term (0: off, the default search), the mesh is chunked and its plan analysed with
:func:`aerial_print_env.geometry.overhang.plan_builds` in slicer mode auto (overhang limit 45 deg,
each chunk supported by the ground, its base cut and the chunks printed before it). Printed per
row: the chunks, the plan's CV, the search's own estimate of the overhang (the term's numerator on
the chosen tree: every cut face counted as supported), the unsupported overhang area in the auto
build directions from the plan analysis (cm^2), and the search's wall time (s).

    python benchmarks/bench_overhang_term.py [--builtins bridge arch] [--tilts 0 20 10] [--weights 0 0.5 2 5]
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace

from aerial_print_env.config import load_config
from aerial_print_env.geometry import builtin_mesh
from aerial_print_env.geometry.chunker import plan_from_search
from aerial_print_env.geometry.meshes import to_manifold
from aerial_print_env.geometry.overhang import plan_builds
from aerial_print_env.geometry.search import beam_search


def row(name: str, tilt: float, weight: float) -> str:
    """One benchmark row: ``name`` chunked with the term at ``weight`` and the auto cones capped at ``tilt`` deg."""
    config = load_config(name, overrides={"search": {"weight_overhang": weight},
                                          "slicer": {"auto_max_tilt_deg": tilt}})
    mesh = builtin_mesh(name)
    t0 = time.perf_counter()
    result = beam_search(to_manifold(mesh), config.fleet, config.search, slicer=config.slicer)
    wall = time.perf_counter() - t0
    plan = plan_from_search(result, float(mesh.volume), float(mesh.bounds[0][2]), config.search.seed,
                            config.fleet.capacities_m3)
    builds = plan_builds(plan, replace(config.slicer, mode="auto"))
    auto = sum(b.chosen.overhang_m2 for b in builds.values())
    estimate = f"{result.tree.overhang * 1e4:.1f}" if weight > 0 else "-"
    cap = f"{tilt:g}" if tilt > 0 else "phi_max"
    return (f"  {name:<7} {cap:>8} {weight:>6g} {len(plan.chunks):>6} {plan.cv:>8.4f} {estimate:>13}"
            f" {auto * 1e4:>14.1f} {wall:>8.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--builtins", nargs="+", default=["bridge", "arch"])
    ap.add_argument("--tilts", nargs="+", type=float, default=[0.0, 20.0, 10.0],
                    help="caps on the auto mode's build tilt, deg (0: the plan's phi_max)")
    ap.add_argument("--weights", nargs="+", type=float, default=[0.0, 0.5, 2.0, 5.0],
                    help="values of search.weight_overhang (0: the term off)")
    args = ap.parse_args()
    print(f"# bench_overhang_term: overhang limit 45 deg, slicer mode auto; {os.cpu_count()} CPUs")
    print(f"  {'mesh':<7} {'tilt cap':>8} {'weight':>6} {'chunks':>6} {'CV':>8} {'search [cm2]':>13}"
          f" {'auto [cm2]':>14} {'time [s]':>8}")
    for name in args.builtins:
        for tilt in args.tilts:
            for weight in args.weights:
                print(row(name, tilt, weight), flush=True)


if __name__ == "__main__":
    main()
