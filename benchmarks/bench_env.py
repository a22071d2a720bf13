"""Steps per second and real-time factor of the PettingZoo fleet environment, with the number of
UAVs flying during each timed window measured and printed beside every figure.

The fleet's cost grows with the UAVs in the air (a docked UAV is pinned and skipped), so a fleet
speed means nothing without how many fly. Each case times ``--seconds`` simulated seconds of
``env.step`` (classical control through residual mode with zero actions: the same code), policy
50 Hz, controller 100 Hz, physics 500 Hz; ``k`` is counted every step (UAVs off their pads), and
reported as its mean over the window with its least and most:

* ``dome``: the paper's case from the start (8 UAVs, one chunk printing at a time);
* ``1 uav``: the dome's first chunk alone, one UAV, from the start (take-off, then its print);
* ``ring``: the concurrent print (``configs/ring.yaml``, ``preset="concurrent"``) from the start;
* ``4 on ring``: the ring with its four ground chunks' UAVs started mid-print (row 0 of their
  tracks, ``FleetSim.reset(print_start=...)``), the other four docked until their wave;
* ``8 on ring8``: a ring of radius 5 m with eight gateways (eight separate 3.4 L arcs, all
  printable at once), its eight UAVs started mid-print;
* ``8 on ring8 drag``: the same with every airflow term on (downwash, as everywhere, and the rotor
  drag and wind load on the arm that only ``windy`` switches on), in calm air;
* ``8 on ring8 windy``: the same in the ``windy`` scenario (those terms, a 5 m/s wind, Dryden gusts).

Also the cost of MuJoCo's physics alone for the same model and number of ``mj_step`` calls, so
the simulator's own overhead shows. Timings per wall second and per CPU second of the process
(``time.process_time``), the second less inflated on a shared machine. The first run builds and
caches the plans and G-code (minutes); the references are built lazily, when a UAV first needs its
chunk's track, so each case first flies its window once untimed (building and caching them), then
times it ``--repeats`` times from the same state and reports the median by CPU time. Usage::

    python benchmarks/bench_env.py [--seconds 120] [--cases dome "1 uav" "8 on ring8 drag" ...]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import mujoco
import numpy as np

from aerial_print_env.config import load_config
from aerial_print_env.envs.assets import build_assets
from aerial_print_env.envs.parallel import AerialPrintParallelEnv
from aerial_print_env.geometry import chunk_mesh
from aerial_print_env.geometry.builtins import ring_mesh
from aerial_print_env.geometry.plan import BSPNode, ChunkPlan

RING8 = {"fleet": {"pad_radius": 6.5}}  # the eight-arc ring's pads, 1.5 m outside its 5 m wall


def one_chunk(plan: ChunkPlan) -> ChunkPlan:
    """The plan's first chunk alone, on the ground."""
    c = plan.chunks[0]
    return replace(plan, chunks=(c,), tree=BSPNode(chunk_id=c.id), capacities_m3=plan.capacities_m3[:1])


def make_env(case: str) -> tuple[AerialPrintParallelEnv, bool]:
    """The environment of a case, and whether its ground chunks' UAVs start mid-print."""
    if case == "dome":
        return AerialPrintParallelEnv(control_mode="residual"), False
    if case == "1 uav":
        plan = one_chunk(build_assets(load_config()).plan)
        return AerialPrintParallelEnv(plan=plan, fleet={"count": 1}, control_mode="residual"), False
    if case == "ring":
        return AerialPrintParallelEnv(preset="concurrent", control_mode="residual"), False
    if case == "4 on ring":
        return AerialPrintParallelEnv(preset="concurrent", control_mode="residual"), True
    if case.startswith("8 on ring8"):
        cfg = load_config("ring", RING8)
        plan = chunk_mesh(ring_mesh(radius=5.0, gates=8), cfg)
        over = RING8 | ({"scenario": {"aero": {"rotor_drag": True, "arm_load": True}}} if case.endswith("drag") else {})
        windy = {"scenario": "windy"} if case.endswith("windy") else {}
        return AerialPrintParallelEnv(plan=plan, config="ring", overrides=over, control_mode="residual",
                                      **windy), True
    raise ValueError(f"unknown case {case!r}")


def start(env: AerialPrintParallelEnv, mid_print: bool) -> None:
    """Reset the case to its first timed step."""
    env.reset(seed=0)
    if mid_print:  # every ground chunk's UAV starts printing it, at the first row of its track
        graph = env.assets.graph
        ground = {t.id for t in graph.tasks if not t.depends_on}
        start = {s.uav: (s.chunk_id, 0) for s in graph.schedule.slots if s.chunk_id in ground}
        env.sim.reset(0, print_start=start)
        env.rewards_of.reset()


def bench(case: str, seconds: float, repeats: int = 3) -> dict:
    """The case's window flown once untimed (lazy references built), then ``repeats`` timed runs;
    the run of median CPU time."""
    env, mid_print = make_env(case)
    start(env, mid_print)
    window(env, seconds)  # warm-up: the tracks the window needs, built and cached
    runs = []
    for _ in range(max(1, repeats)):
        start(env, mid_print)
        runs.append(window(env, seconds))
    env.close()
    r = sorted(runs, key=lambda x: x["cpu_s"])[len(runs) // 2]
    return {"case": case, **r}


def window(env: AerialPrintParallelEnv, seconds: float) -> dict:
    """One timed window of ``seconds`` simulated seconds from the env's present state."""
    zero = np.zeros(6, np.float32)
    steps = int(round(seconds / env.dt))
    sim, t_start = env.sim, env.sim.time
    flying, printing = np.zeros(steps, np.int64), np.zeros(steps, np.int64)
    t0, c0 = time.perf_counter(), time.process_time()
    done = 0
    for i in range(steps):
        if not env.agents:
            break
        env.step({a: zero for a in env.agents})
        flying[i] = np.count_nonzero(sim.mission.flying)
        printing[i] = np.count_nonzero(sim.mission.phase == 4)  # Phase.PRINT
        done += 1
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim_s = sim.time - t_start
    failed = int(np.count_nonzero(sim.failure))
    # physics alone: the same model, the same number of mj_step calls
    m, d = sim.model, mujoco.MjData(sim.model)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    calls = done * sim.ticks_per_step
    t1, c1 = time.perf_counter(), time.process_time()
    for _ in range(calls):
        mujoco.mj_step(m, d, sim.nstep)
    phys, phys_cpu = time.perf_counter() - t1, time.process_time() - c1
    n = sim.n
    f, p = flying[:done], printing[:done]
    return {"uavs": n, "k_mean": float(f.mean()), "k_min": int(f.min()), "k_max": int(f.max()),
            "printing_mean": float(p.mean()), "failed": failed, "steps": done, "sim_s": sim_s, "wall_s": wall,
            "cpu_s": cpu, "steps_per_s": done / wall, "rtf": sim_s / wall, "rtf_cpu": sim_s / cpu,
            "physics_rtf": sim_s / phys, "physics_rtf_cpu": sim_s / phys_cpu}


CASES = ("dome", "1 uav", "ring", "4 on ring", "8 on ring8", "8 on ring8 drag", "8 on ring8 windy")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=120.0, help="simulated seconds per case")
    ap.add_argument("--cases", nargs="+", choices=CASES, default=list(CASES))
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per case (the median is reported)")
    args = ap.parse_args()
    t = time.perf_counter()
    print(f"{'case':<16} {'UAVs':>4} {'k flying':>12} {'printing':>8} {'failed':>6} {'steps':>6} {'sim s':>6}"
          f" {'wall s':>7} {'cpu s':>7} {'steps/s':>8} {'RTF':>7} {'RTF cpu':>8} {'physics RTF':>12} {'(cpu)':>7}")
    for case in args.cases:
        r = bench(case, args.seconds, args.repeats)
        k = f"{r['k_mean']:.2f} ({r['k_min']}-{r['k_max']})"
        print(f"{r['case']:<16} {r['uavs']:>4} {k:>12} {r['printing_mean']:>8.2f} {r['failed']:>6} {r['steps']:>6}"
              f" {r['sim_s']:>6.1f} {r['wall_s']:>7.2f} {r['cpu_s']:>7.2f} {r['steps_per_s']:>8.0f} {r['rtf']:>6.1f}x"
              f" {r['rtf_cpu']:>7.1f}x {r['physics_rtf']:>11.1f}x {r['physics_rtf_cpu']:>6.1f}x", flush=True)
    print(f"whole run {time.perf_counter() - t:.0f} s (setup and warm-ups included); each row the median of"
          f" {args.repeats} timed windows by CPU time. k flying: mean over the window's steps"
          " (least-most); printing: mean UAVs laying material. RTF: simulated seconds per wall second; RTF cpu:"
          " per CPU second of this process (less disturbed when other work shares the cores).")


if __name__ == "__main__":
    main()
