"""Fleet schedule figures: parallel vs the paper's sequential makespan, and the lower bound.

    python benchmarks/bench_schedule.py            # dome (8 UAVs x 4 L) and shelter (configs/shelter.yaml)
    python benchmarks/run_all.py --only schedule   # the same, its output into benchmarks/results/schedule.txt
    python benchmarks/bench_schedule.py --only shelter
    python benchmarks/bench_schedule.py --only plain    # the shelter chunked without the schedule-aware term
    python benchmarks/bench_schedule.py --only tank     # the shelter in one chunk per tank (8 L), as before

Each case runs exactly what ``aerial-print plan --config <its config> --slice`` runs
(:func:`aerial_print_env.cli.plan.run_plan`: chunk, write and read back ``plan.json``, slice, schedule
with G-code print times), so the "as configured" rows are the CLI's figures; its files go to
``runs/bench_schedule/<case>`` and the shelter's Gantt chart to ``docs/img/shelter_gantt.png``.
Each case is chunked once (``plain``: the shelter chunked with search.weight_concurrency = 0;
``tank``: the shelter chunked without search.max_chunk_volume_l, one 8 L chunk per UAV, with the
concurrency weight of that setting, 0.3, whose sequential makespan is the paper's baseline without
the extra round trips of smaller chunks);
the same plan is then scheduled as configured and in what-if variants that show where the limit
comes from: the separation rule (a smaller airframe, or no
separation at all, which leaves only the rests-on DAG). Per row: chunks, rests-on edges,
conflicting pairs, separation D, parallel and sequential makespans and their ratio, the lower
bound (max of critical path, work per UAV, one-machine bound over conflicting chunks, and the
concurrency bound: sets of which at most alpha chunks fit D apart need sum / alpha, and the
fractional bound: the same with an LP over independent sets, ancestry counted), the gap
to it, the most chunks printing at once and the share of print time run alongside another print.
Wall times are inflated when other work shares the machine.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from aerial_print_env.cli.common import mesh_from_args
from aerial_print_env.cli.plan import run_plan
from aerial_print_env.config import Config, load_config
from aerial_print_env.config.schema import merge, to_mapping
from aerial_print_env.planning import TaskGraph, build_task_graph, violations

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "runs" / "bench_schedule"
GANTT = ROOT / "docs" / "img" / "shelter_gantt.png"
SMALL_AIRFRAME = {"fleet": {"uav": to_mapping(load_config().fleet.uav)}}
NO_SEPARATION = {"schedule": {"ignore_separation": True}}


def cases() -> dict[str, tuple[Path, Config, list[tuple[str, dict]]]]:
    """Per case: its config file, the config (file plus overrides, as the CLI loads it) and its variants."""
    dome_yaml, shelter_yaml = ROOT / "configs" / "dome.yaml", ROOT / "configs" / "shelter.yaml"
    dome = load_config(dome_yaml)  # the paper's case: 8 UAVs x 4 L
    shelter = load_config(shelter_yaml)
    plain = load_config(shelter_yaml, overrides={"search": {"weight_concurrency": 0.0}})
    tank = load_config(shelter_yaml, overrides={"search": {"max_chunk_volume_l": 0.0, "weight_concurrency": 0.3}})
    return {
        "dome": (dome_yaml, dome, [("as configured", {}), ("no separation (DAG only)", NO_SEPARATION)]),
        "shelter": (shelter_yaml, shelter, [
            ("as configured", {}),
            ("default airframe (lifts 4 L, not 8)", SMALL_AIRFRAME),
            ("no separation (DAG only)", NO_SEPARATION),
        ]),
        "plain": (shelter_yaml, plain, [("chunker without schedule term", {})]),
        "tank": (shelter_yaml, tank, [("one chunk per tank (8 L)", {})]),
    }


def concurrency(tg: TaskGraph) -> tuple[int, float]:
    """Most chunks printing at once, and the share of print time spent alongside another print."""
    iv = [(s.start_s, s.end_s) for s in tg.schedule.slots]
    events = sorted([(a, 1) for a, _ in iv] + [(b, -1) for _, b in iv], key=lambda e: (e[0], e[1]))
    most = now = 0
    for _, d in events:
        now += d
        most = max(most, now)
    cuts = sorted({x for a, b in iv for x in (a, b)})
    shared = 0.0
    for lo, hi in zip(cuts, cuts[1:]):
        mid, k = (lo + hi) / 2, 0
        k = sum(a < mid < b for a, b in iv)
        if k >= 2:
            shared += k * (hi - lo)
    total = sum(b - a for a, b in iv)
    return most, shared / total if total else 0.0


def row(case: str, label: str, n_chunks: int, tg: TaskGraph, plan_s: float) -> dict:
    bad = violations(tg) + violations(tg, tg.sequential)
    if bad:
        raise SystemExit(f"{case} / {label}: invalid schedule: {bad[:3]}")
    most, shared = concurrency(tg)
    return {
        "case": case, "label": label, "chunks": n_chunks, "edges": len(tg.edges), "conflicts": len(tg.conflicts),
        "pairs": n_chunks * (n_chunks - 1) // 2, "sep_m": tg.separation.distance,
        "par_h": tg.makespan_s / 3600, "seq_h": tg.sequential_makespan_s / 3600,
        "ratio": tg.sequential_makespan_s / tg.makespan_s, "lb_h": tg.lower_bound_s / 3600,
        "cp_h": tg.bound.critical_path_s / 3600, "work_h": tg.bound.work_s / 3600,
        "clique_h": tg.bound.conflict_s / 3600, "alpha_h": tg.bound.concurrency_s / 3600,
        "frac_h": tg.bound.fractional_s / 3600,
        "gap": tg.makespan_s / tg.lower_bound_s - 1,
        "most": most, "shared": shared, "plan_s": plan_s, "max_ratio": tg.sequential_makespan_s / tg.lower_bound_s,
    }


def run(case: str, config_path: Path, cfg: Config, variants: list[tuple[str, dict]],
        out: Path = OUT, gantt: Path | None = None) -> list[dict]:
    """Plan ``case`` as ``aerial-print plan --config config_path --slice`` does (into ``out / case``), then
    schedule the same plan and G-code under each what-if variant; one row per variant."""
    mesh = mesh_from_args(argparse.Namespace(config=config_path), cfg)
    t0 = time.perf_counter()
    planned = run_plan(cfg, out / case, mesh=mesh, slice_gcode=True, pictures=False)
    plan_s = time.perf_counter() - t0
    plan = planned.plan
    print(f"{case}: {mesh.volume * 1e3:.1f} L, fleet {cfg.fleet.count} x {cfg.fleet.capacity_l[0]:g} L,"
          f" {len(plan.chunks)} chunks, chunked, sliced and scheduled in {plan_s:.1f} s", flush=True)
    if gantt is not None:
        from aerial_print_env.planning.render import render_gantt

        render_gantt(planned.taskgraph, gantt)
    rows = []
    base = to_mapping(cfg)
    for label, override in variants:
        if not override:
            rows.append(row(case, label, len(plan.chunks), planned.taskgraph, plan_s))
            continue
        t1 = time.perf_counter()
        tg = build_task_graph(plan, load_config(overrides=merge(base, override)), planned.toolpaths)
        rows.append(row(case, label, len(plan.chunks), tg, time.perf_counter() - t1))
    return rows


def _run_case(name: str, out: Path, gantt: Path | None) -> list[dict]:
    """One case by name (a top-level function, so that a process pool can run it)."""
    return run(name, *cases()[name], out=out, gantt=gantt)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=sorted(cases()), action="append")
    ap.add_argument("--out", type=Path, default=OUT, help="folder of each case's plan, G-code and schedule")
    ap.add_argument("--gantt", type=Path, default=GANTT, help="where the shelter's Gantt chart goes")
    ap.add_argument("--jobs", type=int, default=1, help="cases run at once, each in its own process (same figures)")
    args = ap.parse_args()
    names = [n for n in cases() if not args.only or n in args.only]
    jobs = [(n, args.out, args.gantt if n == "shelter" else None) for n in names]
    if args.jobs > 1:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            per_case = list(pool.map(_run_case, *zip(*jobs)))
    else:
        per_case = [_run_case(*job) for job in jobs]
    rows = [r for case_rows in per_case for r in case_rows]
    print(f"\n{'case':8} {'variant':36} {'chunks':>6} {'edges':>5} {'conflicts':>9} {'D m':>5} {'par h':>6} "
          f"{'seq h':>6} {'seq/par':>7} {'LB h':>6} {'CP h':>6} {'work h':>6} {'1-mach h':>8} {'alpha h':>7} "
          f"{'frac h':>6} "
          f"{'gap':>6} "
          f"{'most':>4} {'shared':>6} {'plan s':>6}")
    for r in rows:
        print(f"{r['case']:8} {r['label']:36} {r['chunks']:6d} {r['edges']:5d} {r['conflicts']:4d}/{r['pairs']:<4d} "
              f"{r['sep_m']:5.2f} {r['par_h']:6.2f} {r['seq_h']:6.2f} {r['ratio']:7.2f} {r['lb_h']:6.2f} "
              f"{r['cp_h']:6.2f} {r['work_h']:6.2f} {r['clique_h']:8.2f} {r['alpha_h']:7.2f} {r['frac_h']:6.2f}"
              f" {100 * max(r['gap'], 0.0):5.1f}%"
              f" {r['most']:4d} "
              f"{100 * r['shared']:5.1f}% {r['plan_s']:6.1f}")
    print("LB = max(CP: critical path, work: total work / UAVs, 1-mach: one-machine bound over pairwise"
          " conflicting chunks, alpha: sets of which at most alpha chunks print at once, frac: the fractional"
          " colouring of such sets, conflicts and ancestry counted); gap = parallel / LB - 1;"
          " seq/LB caps the ratio any schedule can reach;"
          " most: chunks printing at once at most; shared: print time spent alongside another print;"
          " print times as each case's config says (schedule.print_time); plan s: chunk + slice + schedule"
          " for the configured row, schedule"
          " alone for the others (wall times, inflated by other load on the machine).")
    tank = next((r for r in rows if r["case"] == "tank"), None)
    for r in rows:
        if r["label"] not in ("as configured", "chunker without schedule term", "one chunk per tank (8 L)"):
            continue
        print(f"{r['case']} ({r['label']}): parallel {r['ratio']:.2f}x shorter than sequential"
              f" ({'>=' if r['ratio'] >= 2 else '<'} 2x), {100 * max(r['gap'], 0.0):.1f}% above the lower bound"
              f" ({'within' if r['gap'] <= 0.15 else 'NOT within'} 15%); no schedule of this plan can beat"
              f" {r['max_ratio']:.2f}x; {r['conflicts']} of {r['pairs']} chunk pairs are closer than"
              f" D = {r['sep_m']:.2f} m; at most {r['most']} chunk(s) print at once")
        if tank is not None and r["case"] == "shelter" and r["label"] == "as configured":
            print(f"shelter against the one-chunk-per-tank plan's sequential {tank['seq_h']:.2f} h:"
                  f" {tank['seq_h'] / r['par_h']:.2f}x ({'>=' if tank['seq_h'] >= 2 * r['par_h'] else '<'} 2x);"
                  f" parallel {tank['par_h']:.2f} h -> {r['par_h']:.2f} h")


if __name__ == "__main__":
    main()
