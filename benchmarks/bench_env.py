"""Steps per second and real-time factor of the PettingZoo fleet environment at the default rates.

Runs the paper's case (the built-in dome, its plan and schedule) with 8 UAVs, and 1 UAV printing
the dome's first chunk alone (a one-chunk plan), classical control (actions ignored; residual mode
with zero actions runs the same code), policy 50 Hz, controller 100 Hz, physics 500 Hz. The
first run builds and caches the plan, G-code and references (minutes); the timed part is only
``env.step``. Also prints the cost of MuJoCo's physics alone for the same model, so the
simulator's own overhead shows. Timings are given per wall second and per CPU second of the
process (``time.process_time``), the second less inflated on a shared machine. Usage::

    python benchmarks/bench_env.py [--seconds 120] [--uavs 1 8]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import mujoco
import numpy as np

from aerial_print_env.envs.assets import build_assets
from aerial_print_env.envs.parallel import AerialPrintParallelEnv
from aerial_print_env.config import load_config
from aerial_print_env.geometry.plan import BSPNode, ChunkPlan


def one_chunk(plan: ChunkPlan) -> ChunkPlan:
    """The plan's first chunk alone, on the ground."""
    c = plan.chunks[0]
    return replace(plan, chunks=(c,), tree=BSPNode(chunk_id=c.id), capacities_m3=plan.capacities_m3[:1])


def bench(n_uavs: int, seconds: float, plan: ChunkPlan) -> dict:
    if n_uavs == 1:
        plan, over = one_chunk(plan), {"fleet": {"count": 1}}
    else:
        over = {"fleet": {"count": n_uavs}}
    env = AerialPrintParallelEnv(plan=plan, overrides=over, control_mode="residual")
    env.reset(seed=0)
    zero = np.zeros(6, np.float32)
    steps = int(round(seconds / env.dt))
    t0, c0 = time.perf_counter(), time.process_time()
    done = 0
    for _ in range(steps):
        if not env.agents:
            break
        env.step({a: zero for a in env.agents})
        done += 1
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim_s = env.sim.time
    flying = int(env.sim.mission.flying.sum())
    # physics alone: the same model, the same number of mj_step calls
    m, d = env.sim.model, mujoco.MjData(env.sim.model)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    calls = done * env.sim.ticks_per_step
    t1, c1 = time.perf_counter(), time.process_time()
    for _ in range(calls):
        mujoco.mj_step(m, d, env.sim.nstep)
    phys, phys_cpu = time.perf_counter() - t1, time.process_time() - c1
    env.close()
    return {"uavs": n_uavs, "steps": done, "sim_s": sim_s, "wall_s": wall, "cpu_s": cpu, "steps_per_s": done / wall,
            "rtf": sim_s / wall, "rtf_cpu": sim_s / cpu, "physics_rtf": sim_s / phys,
            "physics_rtf_cpu": sim_s / phys_cpu, "flying_at_end": flying}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=120.0, help="simulated seconds per run")
    ap.add_argument("--uavs", type=int, nargs="+", default=[1, 8], help="1 (one chunk) and/or the dome's fleet size")
    args = ap.parse_args()
    t = time.perf_counter()
    plan = build_assets(load_config()).plan
    print(f"assets ready in {time.perf_counter() - t:.1f} s (cached after the first run)")
    print(f"{'UAVs':>4} {'steps':>7} {'sim s':>7} {'wall s':>7} {'cpu s':>7} {'steps/s':>8} {'RTF':>7} {'RTF cpu':>8}"
          f" {'physics-only RTF':>17} {'(cpu)':>7}")
    for n in args.uavs:
        r = bench(n, args.seconds, plan)
        print(f"{r['uavs']:>4} {r['steps']:>7} {r['sim_s']:>7.1f} {r['wall_s']:>7.2f} {r['cpu_s']:>7.2f}"
              f" {r['steps_per_s']:>8.0f} {r['rtf']:>6.1f}x {r['rtf_cpu']:>7.1f}x {r['physics_rtf']:>16.1f}x"
              f" {r['physics_rtf_cpu']:>6.1f}x")
    print("RTF: simulated seconds per wall second; RTF cpu: per CPU second of this process (less disturbed"
          " when other work shares the cores). Targets: 8 UAVs >= 40x real time on one core.")


if __name__ == "__main__":
    main()
