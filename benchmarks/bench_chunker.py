"""Benchmark of the chunker: wall time, chunks, CV and chunk sizes for the built-in meshes.

Run: python benchmarks/bench_chunker.py [--repeat N] [--only NAME ...]
The dome with 8 UAVs of 4 L is the paper's case; it is run with the default look-ahead cost and,
for comparison, with the plain CV cost (``cv``: this search's candidates and pruning) and with the
paper's search as written (``paper``: plain CV, every vertex projection an offset, no thinning or
pruning, the paper's stopping rule). ``room 12x8`` is a procedural 64 L room with a door and
windows for 12 tanks of 8 L: the mesh fills the fewest tanks (8) exactly, and aiming at 8 chunks a
cut leaves a side in two pieces, so the search ends with 9; the balancing pass (sliding each cut
along its normal) evens them out. ``ring 9x8`` is a 64 L ring with a doorway for 9 tanks of 8 L,
with the balancing pass and without it (``search.balance_iterations: 0``). Times are wall-clock
(best of --repeat) and process CPU time on this machine; other load on the machine inflates them. The search
itself is bounded by rounds and evaluations, not time.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

from aerial_print_env.config import Config, ExtruderConfig, FleetConfig, SearchConfig
from aerial_print_env.geometry import SearchBoundError, builtin_mesh, chunk_mesh
from aerial_print_env.geometry.cost import fewest_equal_chunks
from aerial_print_env.geometry.procedural import procedural_mesh

CASES = [
    # name, mesh, UAVs, litres each, cost
    ("dome", "dome", 8, 4.0, "lookahead"),
    ("dome (CV)", "dome", 8, 4.0, "cv"),
    ("dome (paper)", "dome", 8, 4.0, "paper"),
    ("dome 7x4", "dome", 7, 4.0, "lookahead"),
    ("dome 7x4 (CV)", "dome", 7, 4.0, "cv"),
    ("box", "box", 4, 7.0, "lookahead"),
    ("tower", "tower", 8, 4.0, "lookahead"),
    ("arch", "arch", 6, 6.0, "lookahead"),
    ("shelter", "shelter", 12, 80.0, "lookahead"),
    ("shelter 64x8", "shelter", 64, 8.0, "lookahead"),
    ("room 12x8", "room:64", 12, 8.0, "lookahead"),
    ("ring 9x8", "ring:64:0.5:0.8", 9, 8.0, "lookahead"),
    ("ring 9x8 (unbal)", "ring:64:0.5:0.8", 9, 8.0, "lookahead", {"balance_iterations": 0}),
]


def _mesh(name: str):
    """A built-in mesh by name, or ``shape:litres[:a:b]`` for a procedural one (geometry/procedural.py)."""
    if ":" in name:
        shape, litres, *ab = name.split(":")
        return procedural_mesh(shape, float(litres) * 1e-3, *map(float, ab))
    return builtin_mesh(name)


def run_case(mesh_name: str, count: int, litres: float, cost: str, repeat: int, search: dict | None = None) -> dict:
    """Chunk one case ``repeat`` times (``search``: settings besides the cost); the best wall time and
    the plan's figures."""
    mesh = _mesh(mesh_name)
    # the chunker reads only the tanks' volumes; foam, so that a fleet of 80 L tanks is one that flies
    fleet = FleetConfig.uniform(count, litres, extruder=ExtruderConfig(material="pu_foam"))
    cfg = Config(fleet=fleet, search=replace(SearchConfig(), cost=cost, **(search or {})))
    k = fewest_equal_chunks(mesh.volume, cfg.fleet.capacities_m3)
    best_wall, best_cpu, plan, error = float("inf"), float("inf"), None, ""
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        try:
            plan = chunk_mesh(mesh, cfg)
        except SearchBoundError as exc:
            error = str(exc)
        best_wall = min(best_wall, time.perf_counter() - w0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    row = {"wall_s": best_wall, "cpu_s": best_cpu, "volume_l": mesh.volume / 1e-3, "k": k, "error": error}
    if plan is not None:
        vols = plan.volumes_m3 / 1e-3
        row.update(chunks=len(plan.chunks), cv=plan.cv, min_l=vols.min(), max_l=vols.max())
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--only", nargs="*", default=None, help="case names to run (default: all)")
    args = parser.parse_args()
    builtin_mesh("dome")  # build the meshes' caches outside the timings
    header = f"{'case':<16} {'mesh [L]':>8} {'fleet':>7} {'cost':>9} {'wall [s]':>8} {'CPU [s]':>7} " \
             f"{'chunks':>6} {'fewest':>6} {'CV':>9} {'min [L]':>8} {'max [L]':>8}"
    print(header)
    print("-" * len(header))
    for name, mesh, count, litres, cost, *search in CASES:
        if args.only and name not in args.only and name.split()[0] not in args.only:
            continue
        r = run_case(mesh, count, litres, cost, args.repeat, *search)
        fleet = f"{count}x{litres:g}"
        if "chunks" in r:
            print(f"{name:<16} {r['volume_l']:>8.2f} {fleet:>7} {cost:>9} {r['wall_s']:>8.2f} {r['cpu_s']:>7.2f} "
                  f"{r['chunks']:>6d} {r['k']:>6d} {r['cv']:>9.2e} {r['min_l']:>8.3f} {r['max_l']:>8.3f}")
        else:
            print(f"{name:<16} {r['volume_l']:>8.2f} {fleet:>7} {cost:>9} {r['wall_s']:>8.2f} {r['cpu_s']:>7.2f} "
                  f"  no feasible tree: {r['error']}")


if __name__ == "__main__":
    main()
