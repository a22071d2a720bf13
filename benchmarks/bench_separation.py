"""The separation distance D checked by simulation: two UAVs printing side by side, nozzle RMS against distance.

The planner never lets two chunks closer than D (``geometry.separation``: D = 2 (s + r) + m, from
the airframe's half span s, the arm's horizontal reach r and the safety margin m) print at the same
time. Whether that geometric D is safe, too cautious or not enough is a question for the air
between the UAVs (rotor downwash, ``sim.aero``), so this benchmark flies it: two identical square
slabs (``--size`` m wide, ``--height`` m high) on the ground, their footprints ``d`` apart along x,
each printed by its own UAV **at the same time** (``schedule.ignore_separation``, both UAVs
started on the first row of their chunk's track), for ``--seconds`` simulated seconds, classical
control (SE(3)), at distances from ``0.5 D`` to ``2 D``, in ``nominal`` and ``disturbed``, over
``--seeds`` seeds (not tuned on). The reference is the same pair printing ``--far`` D apart (5 D:
out of each other's air) with the same seeds, so the same wind and gust draws (a two-UAV fleet
draws its gusts differently from a one-UAV fleet): ``excess`` is how much the neighbour's nearness
adds to the nozzle RMS. One UAV alone is printed too, for scale. A UAV that fails (a collision of
the two airframes, say) is counted in ``failed``, and the RMS is over the runs without a failure
(NaN where every run failed).

    python benchmarks/bench_separation.py [--seconds 60] [--seeds 1000 1001 1002]
        [--factors 0.5 0.6 0.7 0.8 0.9 1 1.25 1.5 2] [--json benchmarks/results/separation.json]
        [--figure docs/img/separation.png]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

from aerial_print_env.config import Config, load_config
from aerial_print_env.config.schema import to_mapping
from aerial_print_env.envs.assets import build_assets
from aerial_print_env.envs.reward import episode_metrics
from aerial_print_env.geometry.plan import BSPNode, Chunk, ChunkPlan, Plane
from aerial_print_env.sim.world import FleetSim

SCENARIOS = ("nominal", "disturbed")
CAPACITY_L = 4.0


def slab(x0: float, size: float, height: float) -> trimesh.Trimesh:
    """A square slab ``size`` wide, ``height`` high, on the ground, its footprint starting at x = x0."""
    box = trimesh.creation.box((size, size, height))
    box.apply_translation((x0 + size / 2, 0.0, height / 2))
    return box


def pair_plan(gap: float | None, size: float, height: float) -> ChunkPlan:
    """Two slabs whose footprints are ``gap`` apart along x (split by the plane x = 0), or one (``gap`` None)."""
    cap = CAPACITY_L * 1e-3
    if gap is None:
        m = slab(-size / 2, size, height)
        c = Chunk(0, m, float(m.volume), 0, base_plane=None, bounds=())
        return ChunkPlan((c,), BSPNode(chunk_id=0), True, 0.0, 0.0, float(m.volume), (cap,), 0.6)
    cut = Plane((1.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    a, b = slab(-gap / 2 - size, size, height), slab(gap / 2, size, height)
    ca = Chunk(0, a, float(a.volume), 0, base_plane=None, bounds=((cut, -1),))
    cb = Chunk(1, b, float(b.volume), 1, base_plane=None, bounds=((cut, 1),))
    tree = BSPNode(plane=cut, negative=(BSPNode(chunk_id=0),), positive=(BSPNode(chunk_id=1),))
    return ChunkPlan((ca, cb), tree, True, 0.0, 0.0, float(a.volume + b.volume), (cap, cap), 0.6)


def scenario_config(scenario: str, n: int, cache: Path) -> Config:
    """The dome's fleet, arm and slicer settings, ``n`` UAVs, the named scenario, separation ignored."""
    sc = to_mapping(load_config(scenario).scenario)
    return load_config(None, {"fleet": {"count": n, "capacity_l": [CAPACITY_L]}, "scenario": sc,
                              "schedule": {"ignore_separation": True},
                              "env": {"control_mode": "classical", "cache_dir": str(cache)}})


def fly(cfg: Config, plan: ChunkPlan, seed: int, seconds: float) -> dict:
    """Both (or the one) UAV(s) started on their chunk's first row; nozzle RMS per chunk after ``seconds``."""
    assets = build_assets(cfg, plan)
    graph = assets.graph
    sim = FleetSim(cfg, graph, assets.tracks, {c.id: c.mesh for c in plan.chunks})
    start = {graph.schedule.slot(c.id).uav: (c.id, 0) for c in plan.chunks}
    if len(set(start)) != len(plan.chunks):
        raise RuntimeError(f"the schedule gave two chunks to one UAV: {start}")
    sim.reset(seed, print_start=start)
    steps = int(round(seconds / sim.step_dt))
    for _ in range(steps):
        sim.step()
        if sim.nan_reason or sim.failure.any():
            break
    sim.finish()
    whole, per = episode_metrics(sim, assets.paths(cfg.slicer.bead_width))
    return {"rms_mm": [float(per[c.id]["rms_mm"]) for c in plan.chunks], "failed": int((sim.failure != 0).sum()),
            "crash_events": whole["crash_events"], "sim_s": float(sim.time),
            "separation_m": float(graph.separation.distance)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated seconds of printing per run")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1000, 1001, 1002])
    ap.add_argument("--factors", type=float, nargs="+", default=[0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.25, 1.5, 2.0],
                    help="footprint distances as multiples of D")
    ap.add_argument("--size", type=float, default=0.3, help="slab width, m")
    ap.add_argument("--height", type=float, default=0.04, help="slab height, m")
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    ap.add_argument("--far", type=float, default=5.0, help="the reference pair's distance, multiples of D")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--figure", type=Path, default=None)
    ap.add_argument("--replot", type=Path, default=None, help="only draw --figure from this JSON of an earlier run")
    args = ap.parse_args()
    if args.replot:
        figure(json.loads(args.replot.read_text()), args.figure)
        return
    t_all = time.perf_counter()
    out: dict = {"seconds": args.seconds, "seeds": args.seeds, "size_m": args.size, "height_m": args.height,
                 "scenarios": {}}
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp)
        for scenario in args.scenarios:
            alone_cfg = scenario_config(scenario, 1, cache)
            alone = [fly(alone_cfg, pair_plan(None, args.size, args.height), s, args.seconds) for s in args.seeds]
            base = float(np.mean([a["rms_mm"][0] for a in alone]))
            pair_cfg = scenario_config(scenario, 2, cache)
            dist = fly(pair_cfg, pair_plan(4.0, args.size, args.height), args.seeds[0], 0.2)["separation_m"]
            far_runs = [fly(pair_cfg, pair_plan(args.far * dist, args.size, args.height), s, args.seconds)
                        for s in args.seeds]
            far = float(np.mean([r["rms_mm"] for r in far_runs]))
            rows = []
            for f in args.factors:
                gap = f * dist
                runs = [fly(pair_cfg, pair_plan(gap, args.size, args.height), s, args.seconds) for s in args.seeds]
                ok = [r["rms_mm"] for r in runs if not r["failed"]]  # a failed run's beads stop early
                rms = np.array(ok) if ok else np.full((1, 2), np.nan)
                rows.append({"factor": f, "gap_m": gap, "rms_mm": float(rms.mean()), "rms_std_mm": float(rms.std()),
                             "rms_max_mm": float(rms.max()), "excess_mm": float(rms.mean() - far),
                             "failed": int(sum(r["failed"] for r in runs)),
                             "reasons": sorted({e["reason"] for r in runs for e in r["crash_events"]})})
            out["scenarios"][scenario] = {"separation_m": dist, "alone_rms_mm": base, "far_rms_mm": far,
                                          "far_factor": args.far, "rows": rows}
            print(f"{scenario}: D = {dist:.3f} m; nozzle RMS of the pair {args.far:g} D apart {far:.3f} mm (the"
                  f" reference of 'excess'), of one UAV alone {base:.3f} mm (mean over seeds"
                  f" {', '.join(map(str, args.seeds))}; {args.seconds:g} s of printing; 2 UAVs below)")
            print(f"  {'d/D':>5} {'d m':>6} {'RMS mm':>7} {'± sd':>6} {'max mm':>7} {'excess':>7} failed")
            for r in rows:
                why = f" ({', '.join(r['reasons'])})" if r["reasons"] else ""
                print(f"  {r['factor']:>5.2f} {r['gap_m']:>6.3f} {r['rms_mm']:>7.3f} {r['rms_std_mm']:>6.3f}"
                      f" {r['rms_max_mm']:>7.3f} {r['excess_mm']:>+7.3f} {r['failed']:>6}{why}")
    print(f"# {time.perf_counter() - t_all:.0f} s wall")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1) + "\n")
    if args.figure:
        figure(out, args.figure)


def figure(out: dict, path: Path) -> None:
    """Nozzle RMS against d / D per scenario, the far pair as a dotted line, collisions as red crosses."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    crashed = False
    for scenario, res in out["scenarios"].items():
        rows = res["rows"]
        x = [r["factor"] for r in rows]
        line = ax.plot(x, [r["rms_mm"] for r in rows], "o-", label=f"{scenario}: two UAVs")[0]
        ax.axhline(res["far_rms_mm"], color=line.get_color(), ls=":",
                   label=f"{scenario}: the pair {res['far_factor']:g} D apart")
        for r in rows:
            if r["failed"]:
                ax.plot(r["factor"], res["far_rms_mm"], "x", color="red", ms=9, mew=2,
                        label=None if crashed else "airframes collide")
                crashed = True
    ax.axvline(1.0, color="0.5", lw=0.8)
    ax.set_xlabel("footprint distance d / D (geometric separation)")
    ax.set_ylabel("nozzle RMS, mm")
    ax.set_title(f"two UAVs printing side by side ({out['seconds']:g} s, {len(out['seeds'])} seeds)", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)

if __name__ == "__main__":
    main()
