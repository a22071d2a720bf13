"""Training throughput and the wall time to the residual-policy target.

    python benchmarks/bench_training.py                       # steps/s: raw env, and PPO training on 2 envs
    python benchmarks/bench_training.py --config baselines/configs/ppo_generalist.yaml --to-target --seed 1 \
        --run runs/gen_s1                                     # a whole run: time from a fresh start to the target
    python benchmarks/bench_training.py --from-run runs/ppo   # read the time to target of a finished run

The target is the config's ``target_goal``: the held-out check's RMS ratio to the zero residual (the
base controller) at most that, with no coverage lost. ``--to-target`` counts from this process's
start (imports, the envs and the model built, the base's check flown) and trains the config's whole
budget, so its run folder also serves ``baselines/generalist_seeds.py``; it also reports the peak
of the machine's memory in use during the run (``MemTotal - MemAvailable``, sampled every second:
the training process and its batched workers together, shared pages once). Figures are wall-clock
on this machine; other processes on the same cores inflate them.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

STARTED = time.perf_counter()  # a fresh start: before numpy, torch and the package are imported

import numpy as np  # noqa: E402  (after STARTED: the fresh start counts the imports)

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


def memory_in_use_gb() -> float | None:
    """The machine's memory in use now, GB (``/proc/meminfo``: MemTotal - MemAvailable), or None off Linux."""
    try:
        info = dict(line.split(":", 1) for line in Path("/proc/meminfo").read_text().splitlines())
    except OSError:
        return None
    kb = int(info["MemTotal"].split()[0]) - int(info["MemAvailable"].split()[0])
    return kb * 1024 / 1e9


class PeakMemory:
    """The peak of :func:`memory_in_use_gb` while the ``with`` block runs (a sampling thread)."""

    def __init__(self, every_s: float = 1.0) -> None:
        self.every_s, self.start, self.peak = every_s, memory_in_use_gb(), memory_in_use_gb()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)

    def _sample(self) -> None:
        while not self._stop.wait(self.every_s):
            now = memory_in_use_gb()
            if now is not None and (self.peak is None or now > self.peak):
                self.peak = now

    def __enter__(self) -> "PeakMemory":
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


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
    p.add_argument("--to-target", action="store_true",
                   help="train with the config's budget, report the time to target from a fresh start")
    p.add_argument("--seed", type=int, default=None, help="with --to-target: the run's seed (default the config's)")
    p.add_argument("--run", type=Path, default=None, help="with --to-target: keep the run in this folder")
    p.add_argument("--from-run", type=Path, default=None, help="report the time to target of this run folder")
    p.add_argument("--goal", type=float, default=None, help="the target's RMS ratio (default the config's target_goal)")
    args = p.parse_args()

    from aerial_print_env.training.config import load_train_config
    from aerial_print_env.training.train import train

    seed = args.seed
    run_config = args.from_run / "config.yaml" if args.from_run is not None else None
    if run_config is not None and run_config.is_file():  # the run's own settings: its seed and target_goal
        cfg, source = load_train_config(run_config), str(run_config)
    else:
        cfg, source = load_train_config(args.config, {} if seed is None else {"seed": seed}), args.config.name
    print(f"machine: {os.cpu_count()} cores; config {source}: {cfg.algo},"
          f" seed {cfg.seed}, "
          + (f"{cfg.batched_procs} x {cfg.batched}-lane batched" if cfg.batched else f"{cfg.n_envs} x {cfg.vec_env}"))
    if args.from_run is None and not args.to_target:
        rate, rtf = raw_env_rate(cfg, args.raw_steps)
        print(f"raw env (1 env, zero residual): {rate:8.0f} steps/s   real-time factor {rtf:6.1f}x")
        quick = load_train_config(args.config, {"total_timesteps": args.steps, "eval_freq": 0, "checkpoint_freq": 0,
                                                "tensorboard": False, "target_freq": 0, "time_limit_s": 0})
        with tempfile.TemporaryDirectory() as tmp:
            res = train(quick, tmp, progress=False)
        print(f"training ({cfg.algo}, {cfg.n_envs} envs, incl. updates): {res.steps_per_s:8.0f} steps/s"
              f"   ({res.timesteps} steps in {res.wall_time_s:.1f} s)")
    run, offset = args.from_run, None
    if args.to_target:
        run = args.run or Path(tempfile.mkdtemp(prefix="bench_target_"))
        full = cfg if cfg.target_freq else load_train_config(args.config, {"target_freq": 20000, "seed": cfg.seed})
        entered = time.perf_counter()
        with PeakMemory() as memory:
            res = train(full, run, progress=True)
        offset = entered - STARTED + (res.setup_s or 0.0)  # process start -> the target clock's start
        print(f"full run: {res.timesteps} steps in {res.wall_time_s:.0f} s ({res.steps_per_s:.0f} steps/s) -> {run}")
        print(f"fresh start to training: {offset:.0f} s (imports {entered - STARTED:.0f} s, envs, model and the"
              f" base's held-out check {res.setup_s or 0.0:.0f} s)")
        if memory.peak is not None:
            print(f"memory in use on the machine: peak {memory.peak:.1f} GB during the run"
                  f" ({memory.start:.1f} GB before it)")
        (run / "fresh_start.json").write_text(json.dumps({"offset_s": offset}))  # for --from-run
    elif run is not None and (run / "fresh_start.json").is_file():
        offset = float(json.loads((run / "fresh_start.json").read_text())["offset_s"])
    goal = cfg.target_goal if args.goal is None else args.goal
    if run is not None:
        (hit_s, hit_steps), last = time_to_target(run, goal)
        if last is not None:
            rms, base = float(last["rms_mm"]), float(last["baseline_rms_mm"])
            print(f"last target check: RMS {rms:.3f} mm vs the base {base:.3f} mm"
                  f" (ratio {float(last['rms_ratio']):.3f}) at {int(float(last['timesteps']))} steps")
        if hit_s is None:
            print(f"target (RMS ratio <= {goal}, no coverage loss): not reached")
        elif offset is None:
            print(f"wall time to target (RMS ratio <= {goal}): {hit_s:.0f} s of training"
                  f" ({hit_steps} steps)")
        else:
            print(f"time to target (RMS ratio <= {goal}, no coverage loss) from a fresh start:"
                  f" {offset + hit_s:.0f} s ({hit_steps} steps; {hit_s:.0f} s of training)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
