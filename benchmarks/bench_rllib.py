"""The RLlib smoke run: the shared PPO policy of baselines/train_rllib.py on the small world, timed.

    python benchmarks/bench_rllib.py --out benchmarks/results/rllib_smoke.json
    python benchmarks/bench_rllib.py --num-env-runners 1 --iterations 3 --out /tmp/rllib.json

A local Ray, the two-UAV slab (envs.small_world) at a 10 Hz policy with the residual scales of
baselines/configs/ppo.yaml (training.rllib.FINE_RESIDUAL), episodes of at most 65 s
(650 steps; the first UAV finishes at about 326, the second is still printing at the cap), a 32x32 network. It writes
the run's metrics JSON (the figures of baselines/train_rllib.py's metrics.json, the checkpoint left in a
temporary folder) and prints one line per iteration: the mean return of the episodes that ended in it
(summed over the UAVs), RLlib's own (smoothed) mean, the episodes, the UAVs failed per episode, the
steps sampled so far, the iteration's time.
Figures are wall-clock on this machine; other processes on the same cores inflate them.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=5)
    ap.add_argument("--num-env-runners", type=int, default=2)
    ap.add_argument("--train-batch-size", type=int, default=1300)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None, help="the metrics JSON (default: print only)")
    args = ap.parse_args()

    from aerial_print_env.training.rllib import FINE_RESIDUAL, RLlibSettings, train_rllib

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        env = {"policy_rate_hz": 10.0, "max_episode_s": 65.0, **FINE_RESIDUAL, "cache_dir": str(Path(tmp) / "cache")}
        s = RLlibSettings(iterations=args.iterations, seed=args.seed, num_env_runners=args.num_env_runners,
                          train_batch_size=args.train_batch_size, minibatch_size=128, num_epochs=4, hidden=(32, 32),
                          env_config={"small_world": True, "overrides": {"env": env}})
        result = train_rllib(s, Path(tmp) / "run", log=lambda msg: None)
        metrics = json.loads(result.metrics_path.read_text())
    metrics["settings"]["env_config"]["overrides"]["env"].pop("cache_dir")
    metrics["command"] = "python benchmarks/bench_rllib.py " + " ".join(
        f"--{k.replace('_', '-')} {v}" for k, v in vars(args).items() if k != "out" and v is not None)
    metrics["process_wall_s"] = time.perf_counter() - t0
    cpus = metrics["cluster_resources"].get("CPU")
    print(f"ray {metrics['ray_version']}, {s.num_env_runners} env runners, CPUs {cpus};"
          f" ray init {metrics['ray_init_s']:.1f} s, build {metrics['build_s']:.1f} s")
    print("iteration  return_mean  rllib_mean     episodes  uav_failures  env_steps  agent_steps  iter_s")
    for r in metrics["iterations"]:
        ret, last = (("-" if v is None else f"{v:.2f}") for v in (r["iter_episode_return_mean"],
                                                                  r["episode_return_mean"]))
        fails = "-" if r["iter_uav_failures_mean"] is None else f"{r['iter_uav_failures_mean']:.2f}"
        print(f"{r['iteration']:9d}  {ret:>11}  {last:>13}  {r['iter_episodes']:8d}  {fails:>12}"
              f"  {r['env_steps_sampled_lifetime']:9d}  {r['agent_steps_sampled_lifetime']:11d}"
              f"  {r['time_this_iter_s']:6.1f}")
    print(f"weights moved {metrics['weights_change_l2']:.3g} (L2); whole run {metrics['process_wall_s']:.0f} s")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(metrics, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
