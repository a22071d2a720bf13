"""Why the shelter print crashes: chunk pairs whose material rises into the rotors of the UAV
printing the other, measured on the plan's G-code.

    python benchmarks/shelter_clearance.py --plan /tmp/shelter_plan [--sim /tmp/shelter_plan/sim_nominal]

A UAV prints with its body a fixed arm length above the nozzle (the arm hanging straight down),
its rotor discs reaching ``R = rotor_arm + rotor_radius`` around the hub, their lowest point
``c = arm length - rotor_radius`` above the nozzle. For chunks A and B, the lead of B over A is the
largest ``z_B - z_A`` over A's extruding points p and B's extruding points q less than R apart in
plan view: if B is printed before A and its lead exceeds c, A's UAV flies its rotors into B's
material while printing A. Printed: the pairs with a lead above c, those that block each other
(no order of the two is safe with this arm), how many the plan's schedule starts the blocker
first, the shortest arm that leaves no pair blocking both ways, and, with ``--sim``, the crashes
of that run with the chunk each UAV was printing, and how the chunks' flown print times compare
with the schedule's.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from aerial_print_env.config import load_config
from aerial_print_env.envs.assets import load_plan_dir


def leads(points: dict[int, np.ndarray], reach: float) -> dict[tuple[int, int], float]:
    """Lead of B over A (m, > 0 only) for every ordered pair of chunks whose points come within ``reach``."""
    ids = sorted(points)
    trees = {c: cKDTree(points[c][:, :2]) for c in ids}
    lo = {c: points[c].min(0) for c in ids}
    hi = {c: points[c].max(0) for c in ids}
    out = {}
    for a in ids:
        for b in ids:
            if a == b or np.any(lo[b][:2] > hi[a][:2] + reach) or np.any(hi[b][:2] < lo[a][:2] - reach):
                continue
            if hi[b][2] <= lo[a][2]:
                continue
            near = trees[b].query_ball_point(points[a][:, :2], reach)
            zb, za = points[b][:, 2], points[a][:, 2]
            best = max((zb[js].max() - za[k] for k, js in enumerate(near) if js), default=-np.inf)
            if best > 0:
                out[(a, b)] = float(best)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plan", type=Path, required=True, help="the shelter's plan folder (aerial-print plan --slice)")
    ap.add_argument("--sim", type=Path, help="a simulate run of it (its metrics.json), for the crashes")
    ap.add_argument("--points", type=int, default=2000, help="extruding points sampled per chunk")
    args = ap.parse_args()
    cfg = load_config(args.plan / "config.yaml")
    _, toolpaths, *_ = load_plan_dir(args.plan, cfg)
    u, arm = cfg.fleet.uav, cfg.fleet.arm
    length = arm.length_to_joint + arm.length_to_nozzle
    reach, clear = u.rotor_arm + u.rotor_radius, length - u.rotor_radius
    pts = {}
    for c, tp in toolpaths.items():
        p = np.asarray(tp.end)[tp.extruding]
        pts[c] = p[:: max(1, len(p) // args.points)]
    lead = leads(pts, reach)
    sched = json.loads((args.plan / "schedule.json").read_text())
    start = {c["id"]: c["start_s"] for c in sched["chunks"]}
    blocking = {k: v for k, v in lead.items() if v > clear}
    mutual = [(a, b) for (a, b) in blocking if a < b and (b, a) in blocking]
    first = [(a, b) for (a, b) in blocking if start[b] < start[a]]
    both = [min(lead[(a, b)], lead[(b, a)]) for (a, b) in lead if a < b and (b, a) in lead]
    print(f"{len(toolpaths)} chunks; arm {length:.3f} m, rotor reach R = {reach:.3f} m, rotor bottom"
          f" c = {clear:.3f} m above the nozzle ({args.points} points per chunk)")
    print(f"ordered pairs with a lead > 0 (B above A within R): {len(lead)}")
    print(f"blocking pairs (lead > c: B printed first puts its material in A's rotors): {len(blocking)}")
    print(f"  of which pairs blocking each other (no safe order with this arm): {len(mutual)}")
    print(f"  the plan's schedule starts the blocker first: {len(first)}")
    if both:
        need = max(both) + u.rotor_radius
        print(f"shortest arm with no pair blocking both ways: {need:.3f} m (largest mutual lead {max(both):.3f} m"
              f" + rotor radius); mutual leads p50 / p90 / max {np.percentile(both, 50):.3f} /"
              f" {np.percentile(both, 90):.3f} / {max(both):.3f} m")
    if args.sim:
        m = json.loads((args.sim / "metrics.json").read_text())
        planned = {c["id"]: c["print_s"] for c in sched["chunks"]}
        ratio = [(c["end_s"] - c["start_s"]) / planned[int(k)] for k, c in m["chunks"].items()
                 if c.get("state") == "done"]
        if ratio:
            print(f"chunks done in the run: {len(ratio)}; their flown print time over the schedule's"
                  f" ({sched['durations']}) print time: mean {np.mean(ratio):.2f}, {min(ratio):.2f}-{max(ratio):.2f}")
        for e in m["whole"]["crash_events"]:
            a = e["chunk"]
            blockers = sorted((b for (x, b) in first if x == a), key=lambda b: -lead[(a, b)])
            why = (f"blocked by {len(blockers)} chunk(s) the plan prints first, lead up to"
                   f" {lead[(a, blockers[0])]:.3f} m") if blockers else "no blocker printed first"
            print(f"crash: UAV {e['uav']} {e['reason']} at {e['time_s']:.1f} s printing chunk {a}"
                  f"{' (hit UAV ' + str(e['hit']) + ')' if e['hit'] >= 0 else ''}; chunk {a}: {why}")


if __name__ == "__main__":
    main()
