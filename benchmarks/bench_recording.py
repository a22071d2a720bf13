"""Cost of recording the UAVs' poses for the viewer (``poses.npz``) in a fleet print.

The same fleet print (the tiny two-chunk plan, two UAVs, classical control, one seed) run by
``report.fleet_print.run_fleet_print`` (the loop of ``aerial-print simulate``) with
``env.record_hz`` 0 (no recording) and the default 10 Hz, alternately, ``--repeat`` times each;
prints the median wall and CPU seconds of the episode loop (``metrics.json``'s ``wall_seconds``,
no final.png) and the overhead. Also times :meth:`PoseRecorder.record` alone on the same
simulator (per call, and as a share of a step), the figure that does not depend on the machine's
other load. Usage::

    python benchmarks/bench_recording.py [--seconds 40] [--repeat 5]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from aerial_print_env.config import load_config
from aerial_print_env.config.schema import merge
from aerial_print_env.envs.small_world import SMALL_OVERRIDES, stacked_plan
from aerial_print_env.geometry import save_plan
from aerial_print_env.report.fleet_print import run_fleet_print
from aerial_print_env.viewer.recording import PoseRecorder


def one(plan_dir: Path, out: Path, base: dict, hz: float, seconds: float) -> tuple[float, float]:
    cfg = load_config(None, merge(base, {"env": {"record_hz": hz, "max_episode_s": seconds}}))
    c0 = time.process_time()
    with contextlib.redirect_stdout(io.StringIO()):
        res = run_fleet_print(cfg, plan_dir, out, "se3", seed=0, progress=False, render=False)
    return res.wall_seconds, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=40.0, help="simulated seconds per print")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        save_plan(stacked_plan(), root)
        base = merge(yaml.safe_load(yaml.safe_dump(SMALL_OVERRIDES)), {"env": {"cache_dir": str(root / "cache")}})
        one(root, root / "warm", base, 10.0, 2.0)  # builds and caches the assets, compiles the kernels
        walls: dict[float, list[float]] = {0.0: [], 10.0: []}
        cpus: dict[float, list[float]] = {0.0: [], 10.0: []}
        for _ in range(args.repeat):
            for hz in (0.0, 10.0):
                w, c = one(root, root / f"hz{hz:g}", base, hz, args.seconds)
                walls[hz].append(w)
                cpus[hz].append(c)
        w0, w1 = np.median(walls[0.0]), np.median(walls[10.0])
        c0, c1 = np.median(cpus[0.0]), np.median(cpus[10.0])
        poses = (root / "hz10" / "poses.npz").stat().st_size
        print(f"fleet print of {args.seconds:g} sim s, 2 UAVs, median of {args.repeat}:")
        print(f"  no recording : wall {w0:.3f} s  cpu {c0:.3f} s  (runs: {', '.join(f'{x:.3f}' for x in walls[0.0])})")
        print(f"  10 Hz        : wall {w1:.3f} s  cpu {c1:.3f} s  (runs: {', '.join(f'{x:.3f}' for x in walls[10.0])})")
        print(f"  overhead     : wall {100 * (w1 / w0 - 1):+.2f} %  cpu {100 * (c1 / c0 - 1):+.2f} %;"
              f" poses.npz {poses / 1024:.1f} KiB")

        from aerial_print_env.envs.parallel import AerialPrintParallelEnv

        cfg = load_config(None, base)
        env = AerialPrintParallelEnv(config=cfg, plan=root)
        env.reset(seed=0)
        for _ in range(700):
            env.step({})
        rec = PoseRecorder(env.sim.n, 10.0)
        k = 20000
        t0 = time.perf_counter()
        for _ in range(k):
            rec.next_time = 0.0  # due at every call
            rec.record(env.sim)
        per = (time.perf_counter() - t0) / k
        steps = 200
        t0 = time.perf_counter()
        for _ in range(steps):
            env.step({})
        step = (time.perf_counter() - t0) / steps
        every = cfg.env.policy_rate_hz / 10.0
        print(f"  record() alone: {per * 1e6:.1f} us a call; a step {step * 1e6:.0f} us; at 10 Hz"
              f" (one call per {every:g} steps) {100 * per / every / step:.3f} % of the loop")
        env.close()


if __name__ == "__main__":
    main()
