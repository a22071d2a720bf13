"""The concurrent print, as a new user runs it: plan the ring (``configs/ring.yaml``) with the CLI,
then fly the first ``--seconds`` of it with ``aerial-print simulate``, and report how many chunks the
schedule prints at once and how many UAVs the simulation flew and printed at once. Usage::

    python benchmarks/bench_concurrent.py [--seconds 300] [--scenario nominal] [--out /tmp/ring_bench]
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
    ap.add_argument("--seconds", type=float, default=300.0, help="simulated seconds of the print")
    ap.add_argument("--scenario", default="nominal")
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
    sim_out = out / f"sim_{args.scenario}"
    cmd = [*CLI, "simulate", str(out), "--scenario", args.scenario, "--max-seconds", f"{args.seconds:g}",
           "--quiet", "--out", str(sim_out)]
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
    print(f"simulated {m['sim_seconds']:.0f} s ({args.scenario}): {len(m['crashes'])} crashes; chunks flown:"
          f" {f.summary(4)}; printing chunks' RMS "
          + ", ".join(f"{v['rms_mm']:.2f}" for v in chunks.values() if v["start_s"] is not None) + " mm")
    print(f"whole run {time.perf_counter() - t:.0f} s")


if __name__ == "__main__":
    main()
