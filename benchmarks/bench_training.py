"""Training throughput and the wall time to the residual-policy target.

    python benchmarks/bench_training.py                       # steps/s: raw env, and PPO training on 2 envs
    python benchmarks/bench_training.py --to-target           # full run: wall time until RMS <= 0.8 x SE(3)
    python benchmarks/bench_training.py --from-run runs/ppo   # read the time to target of a finished run

Figures are wall-clock on this machine; other processes on the same cores inflate them.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def raw_env_rate(cfg, steps: int) -> tuple[float, float]:
    """Env steps/s and real-time factor of one env with the zero residual (no learning)."""
    from aerial_print_env.training.train import default_env_factory

    env = default_env_factory(cfg)()
    zero = np.zeros(env.action_space.shape, env.action_space.dtype)
    env.reset(seed=0)
    dt = float(getattr(env.unwrapped, "dt", float("nan")))
    t0 = time.perf_counter()
    for i in range(steps):
        _, _, term, trunc, _ = env.step(zero)
        if term or trunc:
            env.reset(seed=i + 1)
    wall = time.perf_counter() - t0
    env.close()
    return steps / wall, steps * dt / wall


def time_to_target(run_dir: Path, goal: float) -> tuple[float | None, int | None, dict | None]:
    """First (wall s, steps) at which target.csv's RMS ratio <= goal without coverage loss, and the last row."""
    rows = list(csv.DictReader((run_dir / "target.csv").open()))
    hit = next((r for r in rows if float(r["rms_ratio"]) <= goal
                and float(r["coverage"]) >= float(r["baseline_coverage"]) - 1e-9), None)
    last = rows[-1] if rows else None
    return (float(hit["wall_s"]), int(float(hit["timesteps"]))) if hit else (None, None), last


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", type=Path, default=ROOT / "baselines" / "configs" / "ppo.yaml")
    p.add_argument("--steps", type=int, default=8192, help="training steps for the throughput figure")
    p.add_argument("--raw-steps", type=int, default=2000, help="env steps for the raw figure")
    p.add_argument("--to-target", action="store_true", help="train with the config's budget, report time to target")
    p.add_argument("--from-run", type=Path, default=None, help="report the time to target of this run folder")
    args = p.parse_args()

    from aerial_print_env.training.config import load_train_config
    from aerial_print_env.training.train import train

    cfg = load_train_config(args.config)
    print(f"machine: {os.cpu_count()} cores; config {args.config.name}: {cfg.algo}, {cfg.n_envs} x {cfg.vec_env}")
    if args.from_run is None:
        rate, rtf = raw_env_rate(cfg, args.raw_steps)
        print(f"raw env (1 env, zero residual): {rate:8.0f} steps/s   real-time factor {rtf:6.1f}x")
        quick = load_train_config(args.config, {"total_timesteps": args.steps, "eval_freq": 0, "checkpoint_freq": 0,
                                                "tensorboard": False, "target_freq": 0, "time_limit_s": 0})
        with tempfile.TemporaryDirectory() as tmp:
            res = train(quick, tmp, progress=False)
        print(f"training ({cfg.algo}, {cfg.n_envs} envs, incl. updates): {res.steps_per_s:8.0f} steps/s"
              f"   ({res.timesteps} steps in {res.wall_time_s:.1f} s)")
    run = args.from_run
    if args.to_target:
        run = Path(tempfile.mkdtemp(prefix="bench_target_"))
        full = load_train_config(args.config, {"target_freq": cfg.target_freq or 20000})
        res = train(full, run, progress=True)
        print(f"full run: {res.timesteps} steps in {res.wall_time_s:.0f} s ({res.steps_per_s:.0f} steps/s) -> {run}")
    if run is not None:
        (hit_s, hit_steps), last = time_to_target(run, cfg.target_goal)
        if last is not None:
            rms, base = float(last["rms_mm"]), float(last["baseline_rms_mm"])
            print(f"last target check: RMS {rms:.2f} mm vs SE(3) {base:.2f} mm"
                  f" (ratio {float(last['rms_ratio']):.3f}) at {int(float(last['timesteps']))} steps")
        if hit_s is None:
            print(f"target (RMS ratio <= {cfg.target_goal}, no coverage loss): not reached")
        else:
            print(f"wall time to target (RMS ratio <= {cfg.target_goal}): {hit_s:.0f} s ({hit_steps} steps)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
