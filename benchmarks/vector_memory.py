"""How much memory the batched vector env holds as its lanes cycle through a plan's chunks.

    python benchmarks/vector_memory.py                  # 16 lanes, the generalist's settings, disturbed
    python benchmarks/vector_memory.py --lanes 4 --steps 1000

Steps one batched env (``baselines/configs/ppo_generalist.yaml``'s env settings, one scenario) with
the zero residual and prints the process's resident memory every ``--every`` steps, and how many
chunk simulators the env holds: the lanes share their idle ones (``envs/sim_shelf.py``), so the
count climbs to the most lanes that flew each chunk at once, summed over the chunks, then stays
flat (``--idle-simulators 1``: about lanes + chunks, rebuilding the ones closed). A training worker
is one such env; ``batched_procs`` of them run at once.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import aerial_print_env  # noqa: F401  (registers AerialPrint-v0)
from aerial_print_env.training.config import load_train_config

ROOT = Path(__file__).resolve().parents[1]


def rss_gb() -> float:
    """This process's resident memory now, GB (Linux ``/proc/self/statm``)."""
    return int(Path("/proc/self/statm").read_text().split()[1]) * 4096 / 1e9


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lanes", type=int, default=16)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--every", type=int, default=500)
    ap.add_argument("--scenario", default="disturbed")
    ap.add_argument("--idle-simulators", default="all",
                    help="idle simulators the lanes' shared shelf keeps per chunk: a number, or 'all' (the default)")
    args = ap.parse_args()
    idle = None if args.idle_simulators == "all" else int(args.idle_simulators)
    cfg = load_train_config(ROOT / "baselines" / "configs" / "ppo_generalist.yaml")
    over = dict(cfg.env_kwargs["overrides"])
    over["env"] = {k: v for k, v in over["env"].items() if k != "scenarios"}  # one world per batched env
    venv = gym.make_vec("AerialPrint-v0", num_envs=args.lanes, vectorization_mode="vector_entry_point",
                        scenario=args.scenario, idle_simulators=idle, **{**cfg.env_kwargs, "overrides": over})
    venv.reset(seed=0)
    batched = venv.unwrapped if hasattr(venv, "unwrapped") else venv
    zero = np.zeros((args.lanes, 6), np.float32)
    t0 = time.perf_counter()
    print(f"{args.lanes} lanes, {args.scenario}, the generalist's env settings, idle simulators per chunk:"
          f" {args.idle_simulators}")
    print("steps  resident GB  simulators kept  wall s")
    for k in range(args.steps + 1):
        if k % args.every == 0:
            kept = batched.simulators_kept
            print(f"{k:5d} {rss_gb():12.2f} {kept:16d} {time.perf_counter() - t0:7.0f}", flush=True)
        if k < args.steps:
            venv.step(zero)
    venv.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
