"""The cost of measuring the print: simulator speed while one UAV prints, beads laid, settled and scored.

Runs ``AerialPrint-v0`` (one UAV printing a dome chunk) in classical mode (zero residual) on
``--seconds``-long windows of the G-code from random extrusion segments, for the seeds given,
in ``nominal`` and ``disturbed``, at the default rates (policy 50 Hz, controller 100 Hz,
physics 500 Hz); every step lays beads, and (from the deposition issue on) settles them on
their support and scores them by correspondence. A warm-up episode first (numba compilation,
the cached plan) is not timed. Each scenario runs ``--repeat`` times and the fastest run is
kept. Prints steps per second and the real-time factor per wall and per CPU second, and writes
them as JSON with ``--out``. The script only uses the public
environment API, so that it also runs on an older checkout (``PYTHONPATH=<old checkout>``) for
a before/after comparison on the same machine::

    python benchmarks/bench_deposition.py --label after --out benchmarks/results/bench_deposition_after.json
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import aerial_print_env  # noqa: F401  (registers AerialPrint-v0)


def best_of(repeat: int, scenario: str, seeds: list[int], seconds: float) -> dict:
    """The least disturbed of ``repeat`` runs (highest real-time factor): on a shared machine other
    work only ever slows a run down."""
    runs = [run(scenario, seeds, seconds) for _ in range(repeat)]
    best = max(runs, key=lambda r: r["rtf"])
    return {**best, "repeat": repeat, "rtf_all": [r["rtf"] for r in runs]}


def run(scenario: str, seeds: list[int], seconds: float) -> dict:
    env = gym.make("AerialPrint-v0", scenario=scenario, start="segment", max_episode_s=seconds)
    zero = np.zeros(6, np.float32)
    env.reset(seed=999)
    for _ in range(20):  # warm-up: compilation and caches
        env.step(zero)
    steps, sim_s, wall, cpu, beads = 0, 0.0, 0.0, 0.0, 0
    for seed in seeds:
        env.reset(seed=seed)
        sim = env.unwrapped.sim
        start_beads, t_start = sim.deposition.count, sim.time
        t0, c0 = time.perf_counter(), time.process_time()
        while True:
            _, _, term, trunc, _ = env.step(zero)
            steps += 1
            if term or trunc:
                break
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        sim_s += sim.time - t_start
        beads += sim.deposition.count - start_beads
    env.close()
    return {"scenario": scenario, "seeds": seeds, "steps": steps, "sim_s": sim_s, "wall_s": wall, "cpu_s": cpu,
            "beads": beads, "steps_per_s": steps / wall, "rtf": sim_s / wall, "rtf_cpu": sim_s / cpu}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per episode")
    ap.add_argument("--seeds", type=int, nargs="+", default=[2000, 2001, 2002, 2003])
    ap.add_argument("--scenarios", nargs="+", default=["nominal", "disturbed"])
    ap.add_argument("--repeat", type=int, default=3, help="runs per scenario; the best is kept")
    ap.add_argument("--label", default="", help="a name for this run in the output (e.g. before / after)")
    ap.add_argument("--out", type=Path, default=None, help="write the figures as JSON here")
    args = ap.parse_args()
    rows = [best_of(args.repeat, s, args.seeds, args.seconds) for s in args.scenarios]
    print(f"{'scenario':<10} {'steps':>6} {'sim s':>7} {'beads':>7} {'steps/s':>8} {'RTF':>7} {'RTF cpu':>8}")
    for r in rows:
        print(f"{r['scenario']:<10} {r['steps']:>6} {r['sim_s']:>7.1f} {r['beads']:>7} {r['steps_per_s']:>8.0f}"
              f" {r['rtf']:>6.1f}x {r['rtf_cpu']:>7.1f}x")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"label": args.label, "uavs": 1, "rows": rows}, indent=2) + "\n")
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
