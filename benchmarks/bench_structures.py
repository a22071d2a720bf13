"""Reset cost of the single env with a structure drawn per episode (``env.structures``), one core.

Per family (``family:dome``, ``family:wall``, ``family:tower``, default fleet and slicer, residual
mode): ``--new`` resets that each draw a structure not built before (a fresh, empty cache folder:
the chunker, slicer, task graph and schedule, the drawn chunk's print track, its simulator and the
disk write all run), then ``--cached`` resets over the structures just built (the in-memory pool's
hits; ``env.structure_pool`` holds them all), then ``--new`` resets of a fresh env on the same
cache folder (disk hits). Wall seconds and CPU seconds of the process (``time.process_time``: less
inflated on a shared machine). Before timing, one structure of another seed range is built (the
compiled kernels and imports loaded). The new structures' breakdown: the pipeline's stages
(``StructurePool.last_stages``) and the rest (print track, simulator, disk write). Usage::

    python benchmarks/bench_structures.py [--new 10] [--cached 100] [--families dome wall tower]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core

import argparse  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from aerial_print_env.envs.single import AerialPrintEnv  # noqa: E402


def make(family: str, cache: str, pool: int) -> AerialPrintEnv:
    return AerialPrintEnv(structures=[f"family:{family}"], cache_dir=cache, structure_pool=pool, max_episode_s=2.0)


def timed_reset(env: AerialPrintEnv, seed: int) -> tuple[float, float, dict]:
    t0, c0 = time.perf_counter(), time.process_time()
    _, info = env.reset(seed=seed)
    return time.perf_counter() - t0, time.process_time() - c0, info


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--new", type=int, default=10, help="new structures per family")
    ap.add_argument("--cached", type=int, default=100, help="cached resets per family")
    ap.add_argument("--families", nargs="+", default=["dome", "wall", "tower"])
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as warm:
        make("dome", warm, 2).reset(seed=10**6)  # imports, compiled kernels
    print(f"env.structures = [family:<name>], default config, residual mode; {args.new} new structures"
          f" (seeds 0..{args.new - 1}), {args.cached} cached resets; one core")
    rows, detail = [], []
    for fam in args.families:
        with tempfile.TemporaryDirectory() as cache:
            env = make(fam, cache, max(args.new, 1))
            new_wall, new_cpu, stages = [], [], []
            for seed in range(args.new):
                builds = env.pool.builds
                w, c, info = timed_reset(env, seed)
                if env.pool.builds != builds + 1:
                    raise RuntimeError(f"seed {seed} drew a structure already built: {info['structure']}")
                new_wall.append(w)
                new_cpu.append(c)
                st = dict(env.pool.last_stages)
                st["rest"] = w - sum(st.values())
                a = env.assets
                vol = sum(ch.volume_m3 for ch in a.plan.chunks) * 1e3
                stages.append(st)
                detail.append(f"{fam:6s} {seed:4d} {vol:6.2f} {len(a.plan.chunks):3d} {len(a.tracks[env.cid]):7d}"
                              f" {w:7.3f} {c:7.3f} " + " ".join(f"{st[k]:7.3f}" for k in
                                                            ("chunker", "slicer", "task_graph", "rest"))
                              + "  " + " ".join(f"{k}={v:g}" for k, v in info["structure"]["params"].items()))
            builds = env.pool.builds
            hit_wall, hit_cpu = [], []
            for i in range(args.cached):
                w, c, _ = timed_reset(env, i % args.new)
                hit_wall.append(w)
                hit_cpu.append(c)
            if env.pool.builds != builds:
                raise RuntimeError("a cached reset rebuilt its structure")
            env.close()
            disk = make(fam, cache, max(args.new, 1))
            disk_wall = [timed_reset(disk, seed)[0] for seed in range(args.new)]
            if disk.pool.builds or disk.pool.loads != args.new:
                raise RuntimeError(f"disk resets: {disk.pool.builds} builds, {disk.pool.loads} loads")
            disk.close()
        rows.append(f"{fam:7s} {np.median(new_wall):9.2f} {np.max(new_wall):7.2f} {np.median(new_cpu):9.2f}"
                    f" {np.max(new_cpu):7.2f} {1e3 * np.median(hit_wall):10.1f} {1e3 * np.median(hit_cpu):9.1f}"
                    f" {1e3 * np.median(disk_wall):9.0f}")
    print("reset s: new structure (wall median, max; cpu median, max); ms: cached in memory (wall, cpu median),"
          " from disk (wall median)")
    print("family  new wall    max  new cpu    max  cached ms   cpu ms   disk ms")
    print("\n".join(rows))
    print("\nnew structures: material L, chunks, track rows of the drawn chunk, reset wall s, cpu s; stage wall s"
          " (rest: print track, simulator, disk write)")
    print("family seed    L  chunks  rows    wall     cpu chunker  slicer   graph    rest  params")
    print("\n".join(detail))


if __name__ == "__main__":
    main()
