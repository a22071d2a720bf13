"""``aerial-print simulate``: print a whole plan with the fleet and the classical controller in MuJoCo.

Writes into the output folder: ``metrics.json`` (the whole print and each chunk: RMS and largest
bead deviation in mm, coverage, precision, material used and planned in litres, print time;
and every crash), ``beads.ply`` (the printed beads, coloured by chunk, with volume, time, chunk
and UAV per point), ``final.png`` (the printed structure), and with ``--video`` ``print.mp4``
(``print.gif`` when imageio has no ffmpeg backend).
Ctrl-C stops the run and still writes these files for what was printed so far.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..config import Config


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` subcommand."""
    p = subparsers.add_parser("simulate", help="print a whole plan with the fleet in MuJoCo (metrics.json, beads.ply,"
                                               " final.png)", description=__doc__)
    p.add_argument("plan_dir", type=Path, metavar="PLAN_DIR",
                   help="folder with plan.json (and gcode/, schedule.json when present)")
    p.add_argument("--scenario", default="nominal",
                   help="nominal, disturbed, or a YAML file with a 'scenario' section (default: nominal)")
    p.add_argument("--config", type=Path, help="YAML config (fleet, slicer, flight, ...); default: the plan's own"
                                                " PLAN_DIR/config.yaml (the settings it was made with), else the"
                                                " defaults")
    p.add_argument("--seed", type=int, default=0, help="episode seed (wind gusts, sensor noise)")
    p.add_argument("--max-seconds", type=float, default=0.0, metavar="S",
                   help="stop after S simulated seconds (default: the schedule's time limit)")
    p.add_argument("--video", action="store_true", help="also write print.mp4 (print.gif without imageio-ffmpeg)")
    p.add_argument("--video-frames", type=int, default=600, help="frames in the video (default 600)")
    p.add_argument("--out", type=Path, help="output folder (default: PLAN_DIR/sim_<scenario>)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=handler)


def handler(args: argparse.Namespace) -> int:
    from ..config import PLAN_CONFIG, load_config
    from ..config.schema import merge
    from ..envs.common import scenario_overrides

    if not (args.plan_dir / "plan.json").is_file():
        raise FileNotFoundError(f"no plan.json in {args.plan_dir} (make one with 'aerial-print chunk' or 'plan')")
    if args.max_seconds < 0 or not math.isfinite(args.max_seconds):
        raise ValueError(f"--max-seconds must be >= 0, got {args.max_seconds}")
    if args.video_frames < 1:
        raise ValueError(f"--video-frames must be >= 1, got {args.video_frames}")
    over = merge(scenario_overrides(args.scenario), {"env": {"control_mode": "classical",
                                                             "max_episode_s": args.max_seconds}})
    config_path = args.config
    if config_path is None and (args.plan_dir / PLAN_CONFIG).is_file():
        config_path = args.plan_dir / PLAN_CONFIG
        if not args.quiet:
            print(f"using the plan's settings, {config_path} (--config to use others)")
    cfg = load_config(config_path, over)
    name = cfg.scenario.name
    out = args.out or args.plan_dir / f"sim_{name}"
    out.mkdir(parents=True, exist_ok=True)
    return run(cfg, args.plan_dir, out, seed=args.seed, video=args.video, frames=args.video_frames,
               quiet=args.quiet)


def run(cfg: Config, plan_dir: Path, out: Path, seed: int = 0, video: bool = False, frames: int = 600,
        quiet: bool = False) -> int:
    """Simulate the plan in ``plan_dir`` and write the results into ``out``; returns the exit code."""
    from ..report.fleet_print import run_fleet_print

    try:
        run_fleet_print(cfg, plan_dir, out, "se3", seed=seed, progress=not quiet,
                        video=video, video_frames=frames)
    except KeyboardInterrupt:
        return 130
    return 0
