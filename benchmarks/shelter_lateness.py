"""How far behind its plan a shelter print runs: each chunk's flown start against its scheduled start.

    python benchmarks/shelter_lateness.py --plan /tmp/sh2/plan --sim /tmp/sh2/plan/sim_nominal

Reads the plan's ``schedule.json`` and the run's ``metrics.json``; prints, in planned order, every
started chunk's UAV, planned start, lateness and flown over planned print time, then the summary.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plan", type=Path, required=True, help="the plan folder (its schedule.json)")
    ap.add_argument("--sim", type=Path, required=True, help="the simulate run (its metrics.json)")
    args = ap.parse_args()
    plan = {c["id"]: c for c in json.loads((args.plan / "schedule.json").read_text())["chunks"]}
    flown = json.loads((args.sim / "metrics.json").read_text())["chunks"]
    rows = sorted((plan[int(k)]["start_s"], int(k), c) for k, c in flown.items() if c.get("start_s") is not None)
    print("chunk  UAV  planned start h  late min  flown / planned print")
    ratios = []
    for start, cid, c in rows:
        ratio = (c["end_s"] - c["start_s"]) / plan[cid]["print_s"] if c.get("end_s") is not None else float("nan")
        ratios.append(ratio)
        print(f"{cid:5d} {c['uav']:4d} {start / 3600:16.2f} {(c['start_s'] - start) / 60:9.1f} {ratio:10.3f}")
    late = np.array([(c["start_s"] - s) / 60 for s, _, c in rows])
    print(f"{len(rows)} of {len(plan)} chunks started; lateness min / median / max {late.min():.1f} /"
          f" {np.median(late):.1f} / {late.max():.1f} min; flown / planned print time"
          f" {np.nanmin(ratios):.3f}-{np.nanmax(ratios):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
