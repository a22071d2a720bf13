"""Env steps per second of the single env and of the batched vector env (N = 1, 4, 16, 64), one core.

The tiny two-chunk slab of the env tests (``envs.small_world``), residual mode with zero
actions, episodes of ``--episode-s`` simulated seconds started at a random segment (so resets are
part of the timing, as in training), in the ``--scenario``. A batched step counts N env steps.
Before timing, every (sub-)env is reset once on each chunk (``options={"chunk": c}``), so the
timing holds no one-time building of a sub-env's simulator for a chunk (as in a long training run,
where that cost is spent in the first episodes), then warmed up for a few steps. The default window,
12800 env steps, is one whole episode for each of 64 lanes (64 x 200 steps of 4 s at 50 Hz): every
run, single or batched at any N, then meets the episodes' ends and resets at the same rate, one per
200 env steps (a shorter window gives the large N fewer resets than the single env, and the batched
run's few calls time a few hundred microseconds, so its fastest round is noisy).
Timings per wall second and per CPU second of the process (``time.process_time``; less inflated
on a shared machine); the ratio is to the single env's, per CPU second; ``us/step`` is CPU
microseconds per env step, ``mj_step us/step`` the share of it that MuJoCo's ``mj_step`` of the
batched world takes alone (timed apart, on a copy of the world's data). All runs are repeated in
``--repeats`` interleaved rounds and each keeps its fastest (as ``timeit`` does: the least
disturbed by other work on the machine). Usage::

    python benchmarks/bench_vector.py [--steps 12800] [--sizes 1 4 16 64] [--scenario disturbed] [--repeats 5]
                                      [--rotor-wrench collective|sites]
"""

from __future__ import annotations

import argparse
import os
import time

import mujoco
import numpy as np

from aerial_print_env.config.env import ROTOR_WRENCHES
from aerial_print_env.envs.single import AerialPrintEnv
from aerial_print_env.envs.small_world import small_world_kwargs
from aerial_print_env.envs.vector import AerialPrintVectorEnv


def kwargs(args: argparse.Namespace) -> dict:
    env = {"max_episode_s": args.episode_s, "start": "segment", "batch_rotor_wrench": args.rotor_wrench}
    return dict(small_world_kwargs(env=env), scenario=args.scenario)


def build_every_chunk(env: AerialPrintEnv | AerialPrintVectorEnv) -> None:
    """Reset on each chunk once: every (sub-)env's simulator for it is built before the timing."""
    chunks = env.envs[0].chunk_ids if isinstance(env, AerialPrintVectorEnv) else env.chunk_ids
    for c in chunks:
        env.reset(seed=0, options={"chunk": c})


def time_single(args: argparse.Namespace) -> tuple[int, float, float]:
    env = AerialPrintEnv(**kwargs(args))
    build_every_chunk(env)
    env.reset(seed=0)
    zero = np.zeros(6, np.float32)
    for _ in range(50):  # warm-up (compiled kernels loaded)
        if any(env.step(zero)[2:4]):
            env.reset()
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(args.steps):
        if any(env.step(zero)[2:4]):
            env.reset()
    return args.steps, time.perf_counter() - t0, time.process_time() - c0


def time_batched(args: argparse.Namespace, n: int) -> tuple[int, float, float, float]:
    env = AerialPrintVectorEnv(n, **kwargs(args))
    build_every_chunk(env)
    env.reset(seed=0)
    zero = np.zeros((n, 6), np.float32)
    for _ in range(20):
        env.step(zero)
    calls = max(1, args.steps // n)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(calls):
        env.step(zero)
    out = calls * n, time.perf_counter() - t0, time.process_time() - c0
    # MuJoCo's share: the world's mj_step alone (on a copy of its data), per env step
    world, sim = env.world, env.envs[0].sim
    data = mujoco.MjData(world.model)
    mujoco.mj_copyData(data, world.model, world.data)
    ticks = 100
    c0 = time.process_time()
    for _ in range(ticks):
        mujoco.mj_step(world.model, data, sim.nstep)
    physics_us = (time.process_time() - c0) / ticks * sim.ticks_per_step / n * 1e6
    return (*out, physics_us)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=12800, help="env steps per run (a batched run: steps // N calls)")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 4, 16, 64])
    ap.add_argument("--scenario", default="disturbed")
    ap.add_argument("--rotor-wrench", default="collective", choices=ROTOR_WRENCHES,
                    help="env.batch_rotor_wrench of the batched world (the single env has a site per rotor either way)")
    ap.add_argument("--episode-s", type=float, default=4.0, help="simulated seconds per episode")
    ap.add_argument("--repeats", type=int, default=5,
                    help="rounds of all runs, one after the other; each run's fastest round (least CPU time) is kept")
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):  # one core
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    print(f"scenario {args.scenario}, {args.steps} env steps per run, episodes of {args.episode_s:g} s,"
          f" zero residual actions, one core, fastest of {args.repeats} interleaved rounds;"
          f" batched world's rotor wrench: {args.rotor_wrench}")
    runs = [("single", 1)] + [("batched", n) for n in args.sizes]
    best: dict[tuple[str, int], tuple[int, float, float]] = {}
    for _ in range(max(1, args.repeats)):  # interleaved, so that a busy spell of the machine hits every run alike
        for kind, n in runs:
            out = time_single(args) if kind == "single" else time_batched(args, n)
            if (kind, n) not in best or out[2] < best[kind, n][2]:
                best[kind, n] = out
    print(f"{'env':<12} {'N':>3} {'steps':>6} {'wall s':>7} {'cpu s':>7} {'steps/s':>8} {'steps/cpu-s':>11}"
          f" {'x single (cpu)':>14} {'us/step':>8} {'mj_step us/step':>15}")
    steps, _, cpu = best["single", 1][:3]
    base = steps / cpu
    for kind, n in runs:
        steps, wall, cpu = best[kind, n][:3]
        physics = f"{best[kind, n][3]:>15.1f}" if kind == "batched" else f"{'':>15}"
        print(f"{kind:<12} {n:>3} {steps:>6} {wall:>7.2f} {cpu:>7.2f} {steps / wall:>8.0f} {steps / cpu:>11.0f}"
              f" {steps / cpu / base:>14.2f} {cpu / steps * 1e6:>8.1f} {physics}")


if __name__ == "__main__":
    main()
