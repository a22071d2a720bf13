"""``aerial-print view``: an interactive 3D view of a run folder in a local web page.

RUN_DIR may be a plan folder (``plan.json``, ``gcode/``, ``schedule.json``), a fleet print's folder
(``aerial-print simulate`` output: ``beads.ply``, ``poses.npz``; its plan is the folder above) or the
demo's folder (``plan/``, ``print_<controller>/``). The page is served on 127.0.0.1 (``--port``,
``--host``) and its address printed; Ctrl-C stops it. ``--export FILE.html`` writes a standalone page
(opens from the disk in any browser, no server, nothing fetched) and ``--export FILE.viser`` viser's
recording, instead of serving.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``view`` subcommand."""
    p = subparsers.add_parser("view", help="interactive 3D view of a plan, its toolpaths, schedule and fleet print",
                              description=__doc__)
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="plan, fleet-print or demo folder")
    p.add_argument("--port", type=int, default=8080, help="port of the local web page (default 8080; 0: any free)")
    p.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1: this machine only)")
    p.add_argument("--print", dest="print_name", metavar="NAME",
                   help="which fleet print of a demo folder (default: the first, e.g. print_se3)")
    p.add_argument("--export", type=Path, metavar="FILE", help="write FILE.html (standalone) or FILE.viser and exit")
    p.add_argument("--seconds", type=float, default=0.0, metavar="S",
                   help="serve for S seconds, then stop (default: until Ctrl-C)")
    p.set_defaults(func=handler)


def handler(args: argparse.Namespace) -> int:
    from ..viewer.app import address, export_view, open_view
    from ..viewer.run import load_run

    if not 0 <= args.port <= 65535:
        raise ValueError(f"--port must be in 0..65535, got {args.port}")
    run = load_run(args.run_dir, args.print_name)
    found = [name for name, ok in (("chunks", run.chunks), ("toolpaths", run.toolpaths),
                                   ("schedule", run.schedule is not None), ("beads", run.beads is not None),
                                   ("poses", run.poses is not None)) if ok]
    where = f" (fleet print {run.print_dir})" if run.print_dir else ""
    print(f"{args.run_dir}: {', '.join(found)}{where}")
    if args.export is not None:
        print(f"wrote {export_view(run, args.export)}")
        return 0
    server, _ = open_view(run, args.host, args.port)
    print(f"viewer at {address(server)} (Ctrl-C to stop)", flush=True)
    try:
        end = time.monotonic() + args.seconds if args.seconds > 0 else float("inf")
        while time.monotonic() < end:
            time.sleep(min(0.5, max(end - time.monotonic(), 0.0)))
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return 0
