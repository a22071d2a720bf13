"""Record seeded fleet episodes' outputs to an .npz, or compare two recordings bit for bit.

A check for speed work that must not change results: record with the old code, record with the
new, compare. Recorded per step: every agent's observation, reward, termination, truncation and
info values (the fleet view as text), ``state()``, MuJoCo's qpos, qvel, ctrl and applied forces,
the tanks; at the end the bead arrays (centre, volume, time, chunk, uav, reference, unsupported),
the tool-axis sums and the failures. Episodes (seeded): the eight-arc ring with its 8 UAVs started
mid-print (zero and random actions), the dome from the start, the concurrent ring mid-print in
``noisy`` (random actions) and ``disturbed``. Usage::

    PYTHONPATH=/path/to/old python benchmarks/episode_digest.py record /tmp/old.npz
    PYTHONPATH=/path/to/new python benchmarks/episode_digest.py record /tmp/new.npz
    python benchmarks/episode_digest.py compare /tmp/old.npz /tmp/new.npz   # exit 1 on any difference
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_env  # the benchmark's cases

from aerial_print_env.envs.parallel import AerialPrintParallelEnv

#: (tag, bench_env case or None for the concurrent ring, steps, scenario, random actions)
EPISODES = (("ring8", "8 on ring8", 1500, None, False), ("ring8_act", "8 on ring8", 500, None, True),
            ("dome", "dome", 1500, None, False), ("noisy", None, 400, "noisy", True),
            ("disturbed", None, 400, "disturbed", False))
_BEADS = ("centre", "volume", "time", "chunk", "uav", "ref", "unsupported")


def episode(case: str | None, steps: int, scenario: str | None, act: bool) -> dict[str, np.ndarray]:
    """One seeded episode's outputs, stacked per step (see the module docstring)."""
    if case is None:
        env, mid = AerialPrintParallelEnv(preset="concurrent", control_mode="residual", scenario=scenario), True
    else:
        env, mid = bench_env.make_env(case)
    env.reset(seed=3)
    if mid:
        graph = env.assets.graph
        ground = {t.id for t in graph.tasks if not t.depends_on}
        env.sim.reset(3, print_start={s.uav: (s.chunk_id, 0) for s in graph.schedule.slots if s.chunk_id in ground})
        env.rewards_of.reset()
    rng = np.random.default_rng(1)
    rec: dict[str, list] = {}

    def put(key: str, value: object) -> None:
        rec.setdefault(key, []).append(np.asarray(value))

    agents, missing = env.possible_agents, np.full(env._obs_space.shape, -999.0, np.float32)
    for _ in range(steps):
        if not env.agents:
            break
        actions = {a: (rng.uniform(-0.3, 0.3, 6) if act else np.zeros(6)).astype(np.float32) for a in env.agents}
        obs, rew, term, trunc, info = env.step(actions)
        put("obs", np.stack([obs.get(a, missing) for a in agents]))
        put("reward", [rew.get(a, -999.0) for a in agents])
        put("terminated", [term.get(a, False) for a in agents])
        put("truncated", [trunc.get(a, False) for a in agents])
        keys = sorted({k for a in info for k in info[a] if k not in ("fleet", "metrics", "chunk_metrics")})
        for a in agents:
            for k in keys if a in info else ():
                v = info[a].get(k)
                put(f"info_{k}", str(v) if isinstance(v, str) else (np.nan if v is None else float(v)))
            put("fleet", str(info[a]["fleet"]) if a in info else "")
        sim = env.sim
        for key, value in (("state", env.state()), ("qpos", sim.data.qpos), ("qvel", sim.data.qvel),
                           ("ctrl", sim.data.ctrl), ("xfrc", sim.data.xfrc_applied), ("material", sim.material)):
            put(key, np.array(value))
    out = {k: np.stack(v) for k, v in rec.items()}
    sim = env.sim
    out.update({"beads_" + k: np.array(getattr(sim.deposition, k)) for k in _BEADS})
    out["tool_axis"] = np.r_[sim.axis_sq, sim.axis_count, sim.axis_max]
    out["failure"], out["extruded"] = sim.failure.copy(), sim.extruded.copy()
    env.close()
    return out


def compare(a: Path, b: Path) -> int:
    """Number of arrays that differ (in shape, dtype or any bit) between two recordings; prints them."""
    x, y = np.load(a), np.load(b)
    bad = sorted(set(x.files) ^ set(y.files))
    for k in bad:
        print(f"only in one recording: {k}")
    for k in sorted(set(x.files) & set(y.files)):
        u, v = x[k], y[k]
        same = u.shape == v.shape and u.dtype == v.dtype and (
            np.array_equal(u.view(np.uint8), v.view(np.uint8)) if u.dtype.kind in "fc" and u.size else
            np.array_equal(u, v))
        if not same:
            print(f"differs: {k}")
            bad.append(k)
    print(f"{len(x.files)} arrays compared, {len(bad)} differ")
    return len(bad)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    sub.add_parser("record").add_argument("out", type=Path)
    cmp = sub.add_parser("compare")
    cmp.add_argument("a", type=Path)
    cmp.add_argument("b", type=Path)
    args = ap.parse_args()
    if args.what == "compare":
        sys.exit(1 if compare(args.a, args.b) else 0)
    arrays = {}
    for tag, case, steps, scenario, act in EPISODES:
        arrays.update({f"{tag}/{k}": v for k, v in episode(case, steps, scenario, act).items()})
        print(f"{tag}: recorded", flush=True)
    np.savez(args.out, **arrays)


if __name__ == "__main__":
    main()
