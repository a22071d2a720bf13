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
import json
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


def part_camera(sim) -> dict:  # noqa: ANN001
    """A camera that frames the printed part."""
    import numpy as np

    lo = np.min([t.extent_lo for t in sim.graph.tasks], axis=0)
    hi = np.max([t.extent_hi for t in sim.graph.tasks], axis=0)
    centre = (lo + hi) / 2
    size = float(np.max(hi - lo))
    return {"lookat": centre, "distance": 2.2 * size + 0.3, "azimuth": 135.0, "elevation": -28.0}


def write_results(env, out: Path, info: dict, interrupted: bool, wall: float, setup_s: float,  # noqa: ANN001
                  steps: int, render: bool = True) -> None:
    """metrics.json, beads.ply and (unless ``render`` is False) final.png for the episode so far."""
    from ..envs.common import episode_metrics

    sim = env.sim
    sim.deposition.finish()
    whole, per = episode_metrics(sim, env.paths)
    doc = {
        "scenario": env.config.scenario.name,
        "interrupted": interrupted,
        "sim_seconds": sim.time,
        "wall_seconds": wall,
        "realtime_factor": sim.time / wall if wall > 0 else None,
        "setup_seconds": setup_s,
        "steps": steps,
        "makespan_planned_s": env.assets.graph.makespan_s,
        "whole": whole,
        "chunks": {str(k): v for k, v in per.items()},
        "crashes": whole["crash_events"],
    }
    (out / "metrics.json").write_text(json.dumps(doc, indent=2, allow_nan=False, default=_plain) + "\n")
    sim.deposition.save_ply(out / "beads.ply")
    if render:
        final_png(sim, out / "final.png")
    print(f"wrote {out / 'metrics.json'}, {out / 'beads.ply'}" + (f", {out / 'final.png'}" if render else "") +
          f" ({whole['beads']} beads, coverage {whole['coverage']:.3f}, RMS {whole['rms_mm']:.2f} mm,"
          f" within 1 mm {whole['within_1mm']:.3f}, unsupported {whole['unsupported']:.3f},"
          f" {whole['crashes']} crashes{', interrupted' if interrupted else ''})")


def _plain(x):  # noqa: ANN001, ANN202
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if hasattr(x, "item"):
        return x.item()
    raise TypeError(f"not JSON serialisable: {x!r}")


def final_png(sim, path: Path) -> None:  # noqa: ANN001
    """The printed structure (beads coloured by chunk): a MuJoCo render, or a matplotlib scatter
    where offscreen rendering is unavailable."""
    import imageio.v2 as imageio

    try:
        img = sim.render(1280, 720, camera=part_camera(sim), max_beads=30000)
        imageio.imwrite(path, img)
        return
    except Exception:
        pass
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..sim.deposition import chunk_colors

    dep = sim.deposition
    fig = plt.figure(figsize=(8, 6))
    ax = fig.add_subplot(projection="3d")
    if dep.count:
        step = max(1, dep.count // 30000)
        c = dep.centre[::step]
        ax.scatter(c[:, 0], c[:, 1], c[:, 2], s=2, c=chunk_colors(dep.chunk[::step]) / 255.0, depthshade=False)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title("printed beads by chunk")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
