"""``aerial-print demo``: the whole pipeline on the built-in dome with its 8-UAV fleet, into a report folder.

Chunks, slices, schedules, prints the dome in MuJoCo with the classical SE(3) controller and the
shipped residual policy, and writes report.md with the pictures and the metrics table.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``demo`` subcommand."""
    from ..report.demo import SHIPPED_POLICY

    p = subparsers.add_parser("demo", help="mesh -> chunks -> schedule -> G-code -> fleet print -> report",
                              description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="report folder (default out/demo)")
    p.add_argument("--quick", action="store_true", help="print only the first --quick-seconds simulated seconds")
    p.add_argument("--quick-seconds", type=float, default=90.0,
                   help="simulated seconds printed with --quick (default 90)")
    p.add_argument("--scenario", default="disturbed", help="nominal, disturbed or a scenario YAML (default disturbed)")
    p.add_argument("--policy", type=Path, default=SHIPPED_POLICY,
                   help="residual policy zip (default: the shipped one)")
    p.add_argument("--no-policy", action="store_true", help="classical controller only")
    p.add_argument("--seed", type=int, default=0, help="search and episode seed")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config key, e.g. --set slicer.layer_height=0.01 (repeatable)")
    p.add_argument("--workers", type=int, default=3,
                   help="fleet prints at once, one process each (default 3: every controller's print at once;"
                        " on 2 cores they share them, which ends sooner than queueing the third)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=handler)


def handler(args: argparse.Namespace) -> int:
    from ..config.schema import merge
    from ..report.demo import run_demo
    from ..config.schema import parse_override

    if args.quick_seconds <= 0:
        raise ValueError(f"--quick-seconds must be > 0, got {args.quick_seconds}")
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    overrides: dict = {}
    for text in args.overrides:
        overrides = merge(overrides, parse_override(text))
    res = run_demo(args.out, quick=args.quick, policy=None if args.no_policy else args.policy,
                   scenario=args.scenario, seed=args.seed, quick_print_s=args.quick_seconds,
                   progress=not args.quiet, overrides=overrides, workers=args.workers)
    width = max(len(k) for k in res.headline) if res.headline else 0
    for k, v in res.headline.items():
        print(f"{k:<{width}}  {v}")
    print(f"report: {res.report}")
    return 0
