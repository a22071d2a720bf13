"""Where a saved plan's schedule gap comes from: the serial conflict clique at the top, against the bound.

    python benchmarks/schedule_gap.py --plan /tmp/shelter_plan --config configs/shelter.yaml

Reads the plan's ``schedule.json`` (the schedule ``aerial-print plan`` chose), ``plan.json`` and its G-code,
and reports: the largest set of the last chunks in print order that are pairwise in conflict (they print
one after another in any schedule), its serial print time, the earliest any of them can start (its
members' heads raised by the fractional span of their ancestors, :func:`raised_windows`), when the saved
schedule starts it and how much else prints in the span; the schedule's concurrency before it; and its
critical chain (what the makespan is the length of).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from aerial_print_env.config import load_config
from aerial_print_env.geometry.plan_io import load_plan
from aerial_print_env.planning import TaskGraph
from aerial_print_env.planning.bounds import lower_bound, raised_windows
from aerial_print_env.planning.build import _prepare
from aerial_print_env.planning.problem import Problem
from aerial_print_env.slicing import read_gcode


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plan", type=Path, required=True, help="folder of plan.json, gcode/ and schedule.json")
    ap.add_argument("--config", type=Path, required=True, help="the YAML config the plan was made with")
    args = ap.parse_args()
    plan = load_plan(args.plan)
    toolpaths = {c.id: read_gcode(args.plan / "gcode" / f"chunk_{c.id}.gcode") for c in plan.chunks}
    prep = _prepare(plan, load_config(args.config), toolpaths)
    p, ids = prep.problem, prep.ids
    tg = TaskGraph.load(args.plan / "schedule.json")
    start = np.array([tg.start_s[c] for c in ids])
    end = np.array([tg.end_s[c] for c in ids])
    h = 3600.0
    top = p.n - 1
    while top > 0 and all(top - 1 in p.conflicts[j] for j in range(top, p.n)):
        top -= 1
    clique = list(range(top, p.n))
    windows = raised_windows(p)
    bound = lower_bound(p, windows)
    serial = float(p.print_s[clique].sum())
    first = float(start[clique].min())
    inside = [i for i in range(p.n) if i < top and end[i] > first]
    before = [i for i in range(p.n) if i < top and end[i] <= first]
    print(f"chunks {p.n}, UAVs {p.k}, all prints {p.print_s.sum() / h:.2f} h, makespan {tg.makespan_s / h:.2f} h,"
          f" lower bound {bound.value / h:.2f} h (gap {tg.makespan_s / bound.value - 1:.1%})")
    print(f"top clique: print-order indices {top}..{p.n - 1} ({len(clique)} chunks, pairwise closer than D),"
          f" serial print {serial / h:.2f} h")
    lo, tail = float(windows.head[clique].min()), float(windows.tail[clique].min())
    print(f"  earliest start of any member (raised heads) {lo / h:.2f} h;"
          f" min head + serial print + min tail {(lo + serial + tail) / h:.2f} h")
    print(f"  the schedule starts it at {first / h:.2f} h and ends at {tg.makespan_s / h:.2f} h:"
          f" {len(inside)} other chunks ({p.print_s[inside].sum() / h:.2f} h of print) overlap that span,"
          f" idle between its members {(tg.makespan_s - first - serial) / h:.2f} h (flights included)")
    print(f"  before it: {len(before)} chunks, {p.print_s[before].sum() / h:.2f} h of print in {first / h:.2f} h"
          f" (mean concurrency {p.print_s[before].sum() / max(first, 1e-9):.2f})")
    back = {s.chunk_id: s.return_s for s in tg.schedule.slots}
    chain, waits = _critical_chain(p, start, end, np.array([back[c] for c in ids]))
    print(f"critical chain (from the last landing back through what each print start waits for): {len(chain)}"
          f" chunks, {p.print_s[chain].sum() / h:.2f} h of print back to back from {start[chain[-1]] / h:.2f} h,"
          f" {waits} of its links conflicts (the rest rests-on edges)")
    print("bound parts, h: " + ", ".join(f"{k} {v / h:.2f}" for k, v in bound.to_json().items()))


def _critical_chain(p: Problem, start: np.ndarray, end: np.ndarray, ret: np.ndarray,
                    tol_s: float = 1e-3) -> tuple[list[int], int]:
    """The chunks of a critical chain, last first: from the last landing, each print start's binding
    cause (a chunk it rests on ending then, else a conflicting one), and how many links are conflicts."""
    i, chain, waits = int(np.argmax(ret)), [], 0
    while i not in chain:
        chain.append(i)
        by_pred = [j for j in p.preds[i] if abs(end[j] - start[i]) <= tol_s]
        by_conflict = sorted(j for j in p.conflicts[i] if abs(end[j] - start[i]) <= tol_s)
        if by_pred:
            i = by_pred[0]
        elif by_conflict:
            i, waits = by_conflict[0], waits + 1
        else:
            break
    return chain, waits


if __name__ == "__main__":
    main()
