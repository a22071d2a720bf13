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
import time
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` subcommand."""
    p = subparsers.add_parser("simulate", help="print a whole plan with the fleet in MuJoCo (metrics.json, beads.ply,"
                                               " final.png)", description=__doc__)
    p.add_argument("plan_dir", type=Path, metavar="PLAN_DIR",
                   help="folder with plan.json (and gcode/, schedule.json when present)")
    p.add_argument("--scenario", default="nominal",
                   help="nominal, disturbed, or a YAML file with a 'scenario' section (default: nominal)")
    p.add_argument("--config", type=Path, help="YAML config (fleet, slicer, flight, ...); defaults otherwise")
    p.add_argument("--seed", type=int, default=0, help="episode seed (wind gusts, sensor noise)")
    p.add_argument("--max-seconds", type=float, default=0.0, metavar="S",
                   help="stop after S simulated seconds (default: the schedule's time limit)")
    p.add_argument("--video", action="store_true", help="also write print.mp4 (print.gif without imageio-ffmpeg)")
    p.add_argument("--video-frames", type=int, default=600, help="frames in the video (default 600)")
    p.add_argument("--out", type=Path, help="output folder (default: PLAN_DIR/sim_<scenario>)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=handler)


def handler(args: argparse.Namespace) -> int:
    from ..config import load_config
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
    cfg = load_config(args.config, over)
    name = cfg.scenario.name
    out = args.out or args.plan_dir / f"sim_{name}"
    out.mkdir(parents=True, exist_ok=True)
    return run(cfg, args.plan_dir, out, seed=args.seed, video=args.video, frames=args.video_frames,
               quiet=args.quiet)


def run(cfg, plan_dir: Path, out: Path, seed: int = 0, video: bool = False, frames: int = 600,  # noqa: ANN001
        quiet: bool = False) -> int:
    """Simulate the plan in ``plan_dir`` and write the results into ``out``; returns the exit code."""
    from tqdm import tqdm

    from ..envs.parallel import AerialPrintParallelEnv
    from ..report.print_files import part_camera, write_results

    t_setup = time.perf_counter()
    env = AerialPrintParallelEnv(config=cfg, plan=plan_dir)
    setup_s = time.perf_counter() - t_setup
    sim = env.sim
    env.reset(seed=seed)
    limit = env.time_limit
    writer = None
    if video:
        from ..sim.video import VideoWriter

        writer = VideoWriter(out / "print", fps=20)
    frame_every = max(1, int(round(limit / frames / env.dt))) if video else 0
    steps, interrupted = 0, False
    t0 = time.perf_counter()
    bar = tqdm(total=round(limit), unit="sim s", disable=quiet, desc=f"simulate ({cfg.scenario.name})",
               dynamic_ncols=True)
    info: dict = {}
    try:
        while env.agents:
            _, _, _, _, info = env.step({})
            steps += 1
            if steps % 50 == 0:
                bar.n = min(round(sim.time), bar.total)
                bar.set_postfix(beads=sim.deposition.count, done=sum(s == "done" for s in sim.chunk_states().values()),
                                refresh=False)
                bar.refresh()
            if writer is not None and steps % frame_every == 0:
                writer.add(sim.render(cfg.env.render_width, cfg.env.render_height, camera=part_camera(sim)))
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
        wall = time.perf_counter() - t0
        write_results(env, out, info, interrupted, wall, setup_s, steps)
        if writer is not None:
            print(f"wrote {writer.close()} ({writer.frames} frames)")
        env.close()
    return 130 if interrupted else 0
