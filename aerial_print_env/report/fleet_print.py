"""One fleet print in the ParallelEnv with a given controller, keeping what the report needs.

The classical controller runs the env in ``classical`` mode; a residual policy (or the nozzle
disturbance observer, :func:`observer_policy`) runs it in ``residual`` mode and acts only for
UAVs that are printing (the phase it was trained in), with
the zero residual (exactly the classical controller) while they take off, wait, transit or land.
The observation's memory fields (``env.error_filter_s``, ``env.observe_previous_action``) are the
environment's own, cleared while a UAV is not printing, so each print starts from a clear memory
as in training. ``aerial-print simulate`` runs this same loop; the files (metrics.json,
beads.ply, final.png, and poses.npz: the UAVs' poses every ``1 / env.record_hz`` s for the
viewer) come from one writer (:mod:`aerial_print_env.report.print_files`); the
bead deviations against time feed the tracking plot.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
from tqdm.auto import tqdm

from ..config import Config
from ..config.schema import from_mapping, merge, to_mapping


def observer_policy(env_cfg: Any) -> Callable[[np.ndarray], np.ndarray]:
    """The nozzle disturbance observer (``se3_dob``) as a batch policy over observations (M, D)
    laid out by ``env_cfg`` (which must observe the commanded-referenced filtered error)."""
    from gymnasium import spaces

    from ..evaluation.controllers import observer_actor

    one = observer_actor(spaces.Box(-1.0, 1.0, (6,), np.float32), env_cfg)
    return lambda x: np.stack([one(row) for row in np.asarray(x)]) if len(x) else np.zeros((0, 6), np.float32)


@dataclass
class FleetPrint:
    """What one fleet print produced."""

    controller: str
    out_dir: Path
    metrics: dict
    bead_time: np.ndarray
    bead_deviation: np.ndarray
    bead_chunk: np.ndarray
    bead_centre: np.ndarray
    bead_unsupported: np.ndarray
    sim_seconds: float
    wall_seconds: float
    interrupted: bool


def run_fleet_print(config: Config, plan_dir: str | Path, out_dir: str | Path, controller: str,
                    policy: Callable[[np.ndarray], np.ndarray] | None = None, seed: int = 0,
                    progress: bool = True, bar_position: int | None = None, render: bool = True,
                    video: bool = False, video_frames: int = 600) -> FleetPrint:
    """Print the plan in ``plan_dir`` with the fleet and write its files into ``out_dir``.

    The one episode loop of ``aerial-print simulate`` and of the demo. ``policy`` None means the
    classical controller; ``render`` False leaves out ``final.png`` (a MuJoCo render of the beads,
    ~30 s on a CPU); ``video`` also writes ``print.mp4`` (``print.gif`` without imageio-ffmpeg)
    of ``video_frames`` frames. Ctrl-C stops the print, writes the files for what was printed
    and raises KeyboardInterrupt again."""
    from .print_files import part_camera, write_results
    from ..envs.parallel import AerialPrintParallelEnv
    from ..viewer.recording import PoseRecorder

    mode = "classical" if policy is None else "residual"
    cfg = from_mapping(Config, merge(to_mapping(config), {"env": {"control_mode": mode}}))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t_setup = time.perf_counter()
    env = AerialPrintParallelEnv(config=cfg, plan=Path(plan_dir))
    setup_s = time.perf_counter() - t_setup
    obs, infos = env.reset(seed=seed)
    sim = env.sim
    zero = np.zeros(env.action_space(env.possible_agents[0]).shape, dtype=np.float32)
    recorder = PoseRecorder(sim.n, cfg.env.record_hz) if cfg.env.record_hz > 0 else None
    if recorder is not None:
        recorder.record(sim)
    writer, frame_every = None, 0
    if video:
        from ..sim.video import VideoWriter

        writer = VideoWriter(out / "print", fps=20)
        frame_every = max(1, int(round(env.time_limit / video_frames / env.dt)))
    bar = tqdm(total=round(env.time_limit), unit="sim s", desc=f"fleet print ({controller})",
               disable=not progress, dynamic_ncols=True, leave=False, position=bar_position)
    steps, interrupted = 0, False
    t0 = time.perf_counter()
    try:
        while env.agents:
            actions: dict[str, Any] = {}
            if policy is not None:
                printing = [a for a in env.agents if infos.get(a, {}).get("phase") == "print"]
                actions = {a: zero for a in env.agents}
                if printing:
                    acts = policy(np.stack([obs[a] for a in printing]))
                    actions.update({a: np.clip(acts[j], -1.0, 1.0) for j, a in enumerate(printing)})
            obs, _, _, _, infos = env.step(actions)
            steps += 1
            if recorder is not None and sim.time + 1e-9 >= recorder.next_time:
                recorder.record(sim)
            if steps % 100 == 0:
                bar.n = min(round(sim.time), bar.total)
                bar.set_postfix(beads=sim.deposition.count, refresh=False)
                bar.refresh()
            if writer is not None and steps % frame_every == 0:
                writer.add(sim.render(cfg.env.render_width, cfg.env.render_height, camera=part_camera(sim)))
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
        wall = time.perf_counter() - t0
        metrics, deviation_mm = write_results(env, out, interrupted, wall, setup_s, steps, render=render,
                                              recorder=recorder)
        if writer is not None:
            print(f"wrote {writer.close()} ({writer.frames} frames)")
    dep = sim.deposition
    n = dep.count
    dev = deviation_mm / 1000.0
    result = FleetPrint(controller=controller, out_dir=out, metrics=metrics, bead_time=dep.time[:n].copy(),
                        bead_deviation=dev, bead_chunk=dep.chunk[:n].copy(), bead_centre=dep.centre[:n].copy(),
                        bead_unsupported=dep.unsupported[:n].copy(), sim_seconds=float(sim.time),
                        wall_seconds=wall, interrupted=interrupted)
    env.close()
    if interrupted:
        raise KeyboardInterrupt
    return result
