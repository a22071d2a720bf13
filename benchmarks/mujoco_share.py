"""Where MuJoCo's time goes in the batched env's shared world, at N = 1, 16 and 64 lanes, for both ways
of handing it the rotors' wrench.

    python benchmarks/mujoco_share.py [--sizes 1 16 64] [--calls 1000]

Builds the batched vector env of ``benchmarks/bench_vector.py`` (the tiny two-chunk slab,
``disturbed``: motor lag on, so each actuator is a filtered one) with ``env.batch_rotor_wrench``
``sites`` (a site actuator per rotor, as the single env) and ``collective`` (the default: one site
actuator per UAV for the summed thrust, the rotors' torques on its free joint), steps it a few times, and
times on a copy of its world's data: one ``mj_step`` call as the env makes it (``nstep`` substeps),
one ``mj_forward``, and the parts of the forward pass that MuJoCo exposes (kinematics, the
composite inertia, the factorisation, the transmission, the velocity, actuation and acceleration
stages). One core, CPU time per call, the fastest of ``--rounds``. The transmission (the actuators'
moment arms) is what grows with site actuators x DoFs: each site actuator's moment comes from a
dense Jacobian over every DoF of the world, a joint actuator's is its gear.
"""

from __future__ import annotations

import argparse
import itertools
import os
import time

import mujoco
import numpy as np

from aerial_print_env.config.env import ROTOR_WRENCHES
from aerial_print_env.envs.small_world import small_world_kwargs
from aerial_print_env.envs.vector import AerialPrintVectorEnv

PARTS = ("mj_kinematics", "mj_comPos", "mj_crb", "mj_factorM", "mj_transmission", "mj_fwdVelocity",
         "mj_fwdActuation", "mj_fwdAcceleration", "mj_fwdPosition", "mj_forward")


def best_us(fn, calls: int, rounds: int) -> float:
    """The fastest of ``rounds`` timings of ``calls`` calls of ``fn``, CPU microseconds per call."""
    best = np.inf
    for _ in range(rounds):
        c0 = time.process_time()
        for _ in range(calls):
            fn()
        best = min(best, time.process_time() - c0)
    return best / calls * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 16, 64])
    ap.add_argument("--calls", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):  # one core
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    print(f"MuJoCo {mujoco.__version__}; disturbed, the tiny slab; CPU us per call, fastest of {args.rounds} x "
          f"{args.calls} calls, one core")
    head = (f"{'rotor wrench':<12} {'N':>3} {'nv':>4} {'nu':>4} {'mj_step':>8}"
            + "".join(f" {p.removeprefix('mj_'):>15}" for p in PARTS))
    print(head + f" {'transmission share of forward':>30}")
    for layout, n in itertools.product(sorted(ROTOR_WRENCHES, reverse=True), args.sizes):  # sites first
        env = AerialPrintVectorEnv(n, **small_world_kwargs(env={"max_episode_s": 4.0, "batch_rotor_wrench": layout}),
                                   scenario="disturbed")
        env.reset(seed=0)
        for _ in range(5):
            env.step(np.zeros((n, 6), np.float32))
        m, nstep = env.world.model, env.envs[0].sim.nstep
        d = mujoco.MjData(m)
        mujoco.mj_copyData(d, m, env.world.data)
        mujoco.mj_forward(m, d)
        step = best_us(lambda: mujoco.mj_step(m, d, nstep), max(1, args.calls // 10), args.rounds)
        mujoco.mj_copyData(d, m, env.world.data)
        mujoco.mj_forward(m, d)
        parts = {p: best_us(lambda f=getattr(mujoco, p): f(m, d), args.calls, args.rounds) for p in PARTS}
        print(f"{layout:<12} {n:>3} {m.nv:>4} {m.nu:>4} {step:>8.1f}" + "".join(f" {parts[p]:>15.1f}" for p in PARTS)
              + f" {parts['mj_transmission'] / parts['mj_forward']:>30.2f}")
        env.close()


if __name__ == "__main__":
    main()
