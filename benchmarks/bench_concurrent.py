"""The concurrent print, as a new user runs it: plan the ring (``configs/ring.yaml``) with the CLI,
then fly it with ``aerial-print simulate`` in each ``--scenario`` (the whole print by default, or
its first ``--seconds``), and report how many chunks the schedule prints at once and how many UAVs
the simulation flew and printed at once, the flown print time against the plan's makespan, and the
nozzle RMS of every chunk (seed 0, classical control). Usage::

    python benchmarks/bench_concurrent.py [--seconds 0] [--scenario nominal disturbed windy] [--out /tmp/ring_bench]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from aerial_print_env.planning.occupancy import occupancy
from aerial_print_env.planning.taskgraph import Schedule, Slot, TaskGraph

CLI = [sys.executable, "-m", "aerial_print_env.cli.main"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=0.0,
                    help="simulated seconds of the print (0: the whole print, up to the schedule's time limit)")
    ap.add_argument("--scenario", nargs="+", default=["nominal", "disturbed", "windy"])
    ap.add_argument("--out", default="/tmp/ring_bench")
    args = ap.parse_args()
    out = Path(args.out)
    t = time.perf_counter()
    cmd = [*CLI, "plan", "--config", "configs/ring.yaml", "--slice", "--no-pictures", "--quiet", "--out", str(out)]
    print("$ aerial-print " + " ".join(cmd[3:]))
    plan = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    print("\n".join(line for line in plan.splitlines() if line.strip()))
    tg = TaskGraph.load(out / "schedule.json")
    occ = occupancy(tg.schedule)
    print(f"schedule: {occ.summary(4)}; makespan {tg.makespan_s / 60:.1f} min")
    rows = []
    for scenario in args.scenario:
        rows.append(fly(out, scenario, args.seconds, tg.makespan_s))
    print(f"\n{'scenario':<10} {'sim s':>7} {'flown/plan':>10} {'crashes':>7} {'chunks done':>11} {'4+ printing':>11}"
          f" {'most':>4} {'RMS mm (mean, max over chunks)':>31}")
    for r in rows:
        print(f"{r['scenario']:<10} {r['sim_s']:>7.0f} {r['ratio']:>10.2f} {r['crashes']:>7} {r['done']:>11}"
              f" {100 * r['four']:>10.0f}% {r['most']:>4} {r['rms_mean']:>16.2f}, {r['rms_max']:.2f}")
    print(f"whole run {time.perf_counter() - t:.0f} s")


def fly(out: Path, scenario: str, seconds: float, makespan_s: float) -> dict:
    """``aerial-print simulate`` of the planned ring in one scenario; its concurrency and figures."""
    sim_out = out / f"sim_{scenario}"
    cmd = [*CLI, "simulate", str(out), "--scenario", scenario, "--quiet", "--out", str(sim_out)]
    if seconds > 0:
        cmd[6:6] = ["--max-seconds", f"{seconds:g}"]
    print("$ aerial-print " + " ".join(cmd[3:]))
    sim = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    print("\n".join(line for line in sim.splitlines() if line.strip()))
    m = json.loads((sim_out / "metrics.json").read_text())
    chunks = m["chunks"]
    # the flown prints as slots: from each chunk's start to its end (or the end of the run)
    flown = Schedule("flown", tuple(Slot(int(c), v["uav"], v["start_s"], v["start_s"], v["end_s"] or m["sim_seconds"],
                                         v["end_s"] or m["sim_seconds"])
                                    for c, v in chunks.items() if v["start_s"] is not None))
    f = occupancy(flown)
    rms = [v["rms_mm"] for v in chunks.values() if v["start_s"] is not None]
    print(f"simulated {m['sim_seconds']:.0f} s ({scenario}): {len(m['crashes'])} crashes; chunks flown:"
          f" {f.summary(4)}; printing chunks' RMS " + ", ".join(f"{x:.2f}" for x in rms) + " mm")
    ends = [v["end_s"] for v in chunks.values() if v["end_s"] is not None]
    return {"scenario": scenario, "sim_s": m["sim_seconds"], "crashes": len(m["crashes"]),
            "done": f"{len(ends)}/{len(chunks)}", "ratio": (max(ends) if ends else m["sim_seconds"]) / makespan_s,
            "four": f.share_at_least(4), "most": f.most,
            "rms_mean": float(sum(rms) / len(rms)) if rms else float("nan"), "rms_max": max(rms, default=float("nan"))}


if __name__ == "__main__":
    main()
