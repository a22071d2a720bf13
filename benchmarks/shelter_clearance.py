"""Why the shelter print crashes: chunk pairs whose material rises into the rotors of the UAV
printing the other, measured on the plan's G-code.

    python benchmarks/shelter_clearance.py --plan /tmp/shelter_plan [--sim /tmp/shelter_plan/sim_nominal]

The leads come from :mod:`aerial_print_env.planning.clearance` (which ``aerial-print plan --slice``
also reports): a UAV prints with its hub the arm's length above the nozzle, its rotor discs reaching
``R = rotor_arm + rotor_radius`` around the hub and hanging ``c = arm length - rotor_radius`` above
the nozzle, so a chunk B that rises more than c above a point of chunk A within R blocks A if B is
printed first. Printed: the pairs with a lead above c, those that block each other
(no order of the two is safe with this arm), how many the plan's schedule starts the blocker
first, the shortest arm that leaves no pair blocking both ways, with ``--arms`` whether
``schedule.rotor_clearance: order`` finds a print order at those arm lengths, and, with ``--sim``, the crashes
of that run with the chunk each UAV was printing, and how the chunks' flown print times compare
with the schedule's.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import networkx as nx
import numpy as np

from aerial_print_env.config import load_config
from aerial_print_env.envs.assets import load_plan_dir
from aerial_print_env.planning.build import clearance_order
from aerial_print_env.planning.clearance import extruding_points, rotor_clearance
from aerial_print_env.planning.dependencies import build_dependency_graph, print_order
from aerial_print_env.planning.errors import PlanningError


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plan", type=Path, required=True, help="the shelter's plan folder (aerial-print plan --slice)")
    ap.add_argument("--sim", type=Path, help="a simulate run of it (its metrics.json), for the crashes")
    ap.add_argument("--arms", type=float, nargs="*", default=[],
                    help="arm lengths (m) at which to try schedule.rotor_clearance: order on the same chunks")
    args = ap.parse_args()
    cfg = load_config(args.plan / "config.yaml")
    plan, toolpaths, *_ = load_plan_dir(args.plan, cfg)
    u, arm = cfg.fleet.uav, cfg.fleet.arm
    length = arm.length_to_joint + arm.length_to_nozzle
    clr = rotor_clearance(extruding_points(toolpaths), cfg.fleet)
    sched = json.loads((args.plan / "schedule.json").read_text())
    start = {c["id"]: c["start_s"] for c in sched["chunks"]}
    first = clr.violated(start)
    leads = sorted(min(clr.blocking[(a, b)], clr.blocking[(b, a)]) for a, b in clr.mutual)
    print(f"{len(toolpaths)} chunks; arm {length:.3f} m, rotor reach R = {clr.reach_m:.3f} m, rotor bottom"
          f" c = {clr.clear_m:.3f} m above the nozzle (planning.clearance: every extruding point, 2 cm grid)")
    print(f"blocking pairs (lead > c: B printed first puts its material in A's rotors): {len(clr.blocking)}")
    print(f"  of which pairs blocking each other (no safe order with this arm): {len(clr.mutual)}")
    print(f"  the plan's schedule starts the blocker first: {len(first)}")
    if leads:
        print(f"shortest arm with no pair blocking both ways: {clr.arm_needed_m(u.rotor_radius):.3f} m (largest"
              f" mutual lead {leads[-1]:.3f} m + rotor radius); mutual leads p50 / p90 / max"
              f" {np.percentile(leads, 50):.3f} / {np.percentile(leads, 90):.3f} / {leads[-1]:.3f} m")
    for length_m in args.arms:  # the same chunks and G-code, a longer arm: can every UAV clear what came before?
        longer = load_config(args.plan / "config.yaml",
                             {"fleet": {"arm": {"length_to_nozzle": length_m - arm.length_to_joint}}})
        graph = build_dependency_graph(plan, longer.schedule.plane_tol, longer.schedule.contact_area_tol)
        edges = graph.number_of_edges()
        try:
            clearance_order(graph, print_order(plan), toolpaths, longer.fleet)
            print(f"arm {length_m:.2f} m: a print order clears every rotor ({graph.number_of_edges() - edges}"
                  f" clearance edges beside the {edges} rests-on edges; longest chain"
                  f" {nx.dag_longest_path_length(graph) + 1} chunks)")
        except PlanningError as e:
            print(f"arm {length_m:.2f} m: refused: {e}")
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
            blockers = sorted((b for (x, b) in first if x == a), key=lambda b: -clr.blocking[(a, b)])
            why = (f"blocked by {len(blockers)} chunk(s) the plan prints first ({', '.join(map(str, blockers))}),"
                   f" lead up to {clr.blocking[(a, blockers[0])]:.3f} m") if blockers else "no blocker printed first"
            print(f"crash: UAV {e['uav']} {e['reason']} at {e['time_s']:.1f} s printing chunk {a}"
                  f"{' (hit UAV ' + str(e['hit']) + ')' if e['hit'] >= 0 else ''}; chunk {a}: {why}")


if __name__ == "__main__":
    main()
