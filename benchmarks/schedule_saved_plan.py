"""Schedule a saved plan again (the scheduler alone), at the configured separation and at wider ones.

    aerial-print plan --config configs/shelter.yaml --slice --out /tmp/shelter_plan --quiet --no-pictures
    python benchmarks/schedule_saved_plan.py --plan /tmp/shelter_plan --config configs/shelter.yaml \\
        --margin 0.2 --margin 0.25

Reads ``plan.json`` and the G-code the first command wrote (``gcode/chunk_<id>.gcode``), then runs
:func:`aerial_print_env.planning.build_task_graph` with the config, ``fleet.safety_margin`` set to each
``--margin`` (D grows by as much) and any ``--schedule KEY=VALUE`` overrides: what ``aerial-print plan
--plan <dir> --slice`` schedules, without slicing again. Per margin: D, conflicting pairs, parallel,
sequential, lower bound, gap, wall time.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import yaml

from aerial_print_env.config import load_config
from aerial_print_env.geometry.plan_io import load_plan
from aerial_print_env.planning import build_task_graph
from aerial_print_env.slicing import read_gcode


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plan", type=Path, required=True, help="folder of plan.json and gcode/ (aerial-print plan)")
    ap.add_argument("--config", type=Path, required=True, help="the YAML config the plan was made with")
    ap.add_argument("--margin", type=float, action="append", help="fleet.safety_margin, m (default: the config's)")
    ap.add_argument("--schedule", action="append", default=[], metavar="KEY=VALUE",
                    help="override schedule.KEY (a YAML value), e.g. order_critical_share=0.5")
    args = ap.parse_args()
    overrides = {}
    for item in args.schedule:
        key, sep, value = item.partition("=")
        if not sep:
            ap.error(f"--schedule takes KEY=VALUE, got {item!r}")
        overrides[key] = yaml.safe_load(value)
    plan = load_plan(args.plan)
    toolpaths = {c.id: read_gcode(args.plan / "gcode" / f"chunk_{c.id}.gcode") for c in plan.chunks}
    margins = args.margin or [load_config(args.config).fleet.safety_margin]
    print(f"{'margin m':>8} {'D m':>6} {'conflicts':>9} {'par h':>6} {'seq h':>6} {'LB h':>6} {'gap':>6} {'s':>6}")
    for margin in margins:
        cfg = load_config(args.config, overrides={"fleet": {"safety_margin": margin}, "schedule": overrides})
        t0 = time.perf_counter()
        tg = build_task_graph(plan, cfg, toolpaths)
        print(f"{margin:8.3f} {tg.separation.distance:6.3f} {len(tg.conflicts):9d} {tg.makespan_s / 3600:6.2f}"
              f" {tg.sequential_makespan_s / 3600:6.2f} {tg.lower_bound_s / 3600:6.2f}"
              f" {tg.makespan_s / tg.lower_bound_s - 1:6.1%} {time.perf_counter() - t0:6.0f}", flush=True)


if __name__ == "__main__":
    main()
