"""The end-to-end demo: the built-in dome and its 8-UAV fleet, from mesh to printed result and report.

Stages, each through its own stage's public API, each writing into ``out``:

1. chunk: ``chunk_mesh`` -> ``plan/plan.json`` (``save_plan``), ``chunks.png``, ``tree.png``;
2. slice: ``slice_plan`` -> ``plan/gcode/chunk_<id>.gcode``, ``plan/layers_<id>.png``;
3. schedule: ``build_task_graph`` (G-code print times) -> ``plan/schedule.json``, ``gantt.png``, ``taskgraph.png``;
4. fleet print in MuJoCo, classical SE(3), SE(3) with the nozzle disturbance observer and the
   shipped residual policy, on the same seed and in the same env settings (the policy's) ->
   ``print_<controller>/`` (metrics.json, beads.ply, final.png), ``final.png``, ``tracking.png``;
5. metrics: ``results.json/csv/md`` (one fleet print per controller) and ``rms.png``;
6. ``report.md`` linking all of it.

``quick`` keeps every stage but prints only the first ``quick_print_s`` simulated seconds (the
whole dome is about 75 simulated minutes of printing). With ``workers`` > 1 the fleet prints of
the controllers run in separate processes (one per core), each with its progress bar.
The held-out evaluation of ``baselines/results`` (the same seeds and policy) is linked, not re-run.
"""

from __future__ import annotations

import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np
from tqdm.auto import tqdm

from ..config import Config, load_config
from ..data import HELD_OUT_RESULTS, SHIPPED_POLICY
from ..evaluation.results import Results
from ..evaluation.tables import write_tables
from .index import ReportIndex, write_report

STAGES = ("chunk", "slice", "schedule", "print se3", "print se3_dob", "print residual", "report")


@dataclass
class DemoResult:
    """Where the report is and the headline figures."""

    out_dir: Path
    report: Path
    headline: dict[str, str]
    stage_seconds: dict[str, float] = field(default_factory=dict)


def demo_config(scenario: str, quick: bool, quick_print_s: float, seed: int,
                overrides: Mapping[str, Any] | None = None) -> Config:
    """The default config (dome, 8 UAVs of 4 L) in ``scenario``, capped in quick mode, plus ``overrides``."""
    from ..config.schema import merge
    from ..envs.common import scenario_overrides

    over: dict[str, Any] = dict(scenario_overrides(scenario))
    over["search"] = {"seed": seed}
    if quick:
        over["env"] = {"max_episode_s": float(quick_print_s)}
    return load_config(None, merge(over, overrides or {}))


OBSERVER = "observer"  # the policy "path" of the se3_dob job


def _load_policy(path: Path | str | None, cfg: Config) -> Callable[[np.ndarray], np.ndarray] | None:
    if path is None:
        return None
    if path == OBSERVER:
        from .fleet_print import observer_policy

        return observer_policy(cfg.env)
    from ..evaluation.policy import load_policy

    return load_policy(path)


def _print_job(cfg: Config, plan_dir: Path, out_dir: Path, name: str, policy_path: Path | None, seed: int,
               progress: bool, position: int | None, render: bool = True) -> Any:
    """One fleet print in a worker process (one torch thread: the other core runs the other print)."""
    from .fleet_print import run_fleet_print

    if policy_path is not None and policy_path != OBSERVER:
        import torch

        torch.set_num_threads(1)
    return run_fleet_print(cfg, plan_dir, out_dir, name, _load_policy(policy_path, cfg), seed=seed,
                           progress=progress, bar_position=position, render=render)


def _warm_up(cfg: Config, plan_dir: Path) -> None:
    """Build the print's assets (references) and compile the simulator's kernels once, here, so that
    the worker processes load both from their caches instead of each building them at once."""
    from ..envs.parallel import AerialPrintParallelEnv

    env = AerialPrintParallelEnv(config=cfg, plan=Path(plan_dir))
    env.reset(seed=0)
    for _ in range(3):
        env.step({})
    env.close()


def _run_prints(jobs: list[tuple[str, Config, Path | None]], plan_dir: Path, root: Path, seed: int,
                progress: bool, workers: int, shown: str) -> dict[str, Any]:
    """The fleet prints of ``jobs`` (name, config, policy), in ``workers`` processes at once (1: here);
    only ``shown``'s print renders its ``final.png``. Each worker keeps to one thread of numerical
    libraries: several processes share the cores."""
    if workers <= 1 or len(jobs) <= 1:
        return {name: _print_job(cfg, plan_dir, root / f"print_{name}", name, ppath, seed, progress, None,
                                 name == shown) for name, cfg, ppath in jobs}
    _warm_up(jobs[0][1], plan_dir)
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    import os

    ctx = multiprocessing.get_context("spawn")  # no inherited rendering contexts
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")  # read by the spawned workers when they import numpy
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx) as pool:
        futures = {name: pool.submit(_print_job, cfg, plan_dir, root / f"print_{name}", name, ppath, seed,
                                     progress, i + 1, name == shown)
                   for i, (name, cfg, ppath) in enumerate(jobs)}
        try:
            return {name: fut.result() for name, fut in futures.items()}
        except KeyboardInterrupt:  # pass it on (a terminal's Ctrl-C reaches them anyway): each writes what it printed
            import os
            import signal

            for proc in list(getattr(pool, "_processes", {}).values()):
                if proc.is_alive():
                    os.kill(proc.pid, signal.SIGINT)
            pool.shutdown(wait=True, cancel_futures=True)
            raise


def shared_settings(policy: Path | None) -> dict[str, Any]:
    """The env settings every controller of the demo runs in: the shipped policy's (policy rate,
    residual scales, observation fields), and the disturbance observer's filtered error."""
    from ..evaluation.controllers import ControllerSpec, with_observer_filter
    from ..evaluation.runner import shared_env_settings

    policies = [ControllerSpec("residual", policy=str(policy))] if policy is not None else []
    shared = with_observer_filter(shared_env_settings(policies))
    shared.setdefault("policy_rate_hz", 10.0)
    shared.setdefault("residual_position", 0.008)
    return shared


def _policy_config(cfg: Config, shared: Mapping[str, Any], learned: bool = True) -> Config:
    """``cfg`` in the demo's shared env settings; a classical controller (not ``learned``) flies its
    own law, without the policy's base and residual filter (as in the evaluation)."""
    from ..config.schema import from_mapping, merge, to_mapping
    from ..evaluation.policy import classical_settings

    env = dict(shared) if learned else classical_settings(shared)
    return from_mapping(Config, merge(to_mapping(cfg), {"env": env}))


def run_demo(out: str | Path, quick: bool = False, policy: str | Path | None = SHIPPED_POLICY,
             scenario: str = "disturbed", seed: int = 0, quick_print_s: float = 90.0,
             progress: bool = True, overrides: Mapping[str, Any] | None = None, workers: int = 3) -> DemoResult:
    """Run the whole pipeline into ``out`` and write ``out/report.md`` (``overrides``: config sections;
    ``workers``: fleet prints at once, in separate processes)."""
    from ..geometry import chunk_mesh, save_plan
    from ..geometry.builtins import dome_mesh
    from ..geometry.render import render_chunks, render_tree
    from ..planning import build_task_graph
    from ..planning.render import render_gantt, render_taskgraph
    from ..slicing import read_gcode, slice_plan
    from .plots import plot_controller_bars, plot_print_quality, plot_tracking

    root = Path(out)
    plan_dir = root / "plan"
    root.mkdir(parents=True, exist_ok=True)
    policy_path = Path(policy) if policy is not None else None
    if policy_path is not None and not policy_path.is_file():
        raise FileNotFoundError(f"no residual policy at {policy_path} (train one with baselines/train_residual.py)")
    cfg = demo_config(scenario, quick, quick_print_s, seed, overrides)
    index = ReportIndex(f"aerial-print demo: the dome, {cfg.fleet.count} UAVs, `{cfg.scenario.name}` scenario"
                        + (" (quick)" if quick else ""))
    times: dict[str, float] = {}
    stages = tqdm(total=len(STAGES), desc="demo", unit="stage", disable=not progress, dynamic_ncols=True)

    def stage(name: str) -> float:
        stages.set_description(f"demo: {name}")
        return time.perf_counter()

    def done(name: str, t0: float) -> None:
        times[name] = time.perf_counter() - t0
        stages.update(1)

    try:
        t0 = stage("chunk")
        plan = chunk_mesh(dome_mesh(), cfg)
        save_plan(plan, plan_dir)
        render_chunks(plan, root / "chunks.png")
        render_tree(plan, root / "tree.png")
        done("chunk", t0)

        t0 = stage("slice")
        files = slice_plan(plan, cfg.slicer, plan_dir, preview=True, progress=progress)
        toolpaths = {cid: read_gcode(p) for cid, p in files.items()}
        done("slice", t0)

        t0 = stage("schedule")
        tg = build_task_graph(plan, cfg, toolpaths)
        tg.save(plan_dir / "schedule.json")
        render_gantt(tg, root / "gantt.png")
        render_taskgraph(tg, root / "taskgraph.png")
        done("schedule", t0)

        index.headline.update({
            "chunks": str(len(plan.chunks)),
            "CV of chunk volumes": f"{plan.cv:.2e}",
            "material": f"{sum(c.volume_m3 for c in plan.chunks) * 1e3:.2f} L",
            "makespan (planned)": f"{tg.makespan_s / 60:.1f} min",
        })
        index.add("chunks.png", "Decomposition", f"{len(plan.chunks)} chunks, CV {plan.cv:.2e} (`plan/plan.json`).")
        index.add("tree.png", "BSP tree")
        index.add("gantt.png", "Schedule", f"Makespan {tg.makespan_s / 60:.1f} min (`plan/schedule.json`).")
        index.add("taskgraph.png", "Rests-on graph")
        first = plan.chunks[0].id
        index.add(f"plan/layers_{first}.png", f"Layer previews (chunk {first})",
                  "Every chunk's G-code is in `plan/gcode/`, its layer previews in `plan/layers_<id>.png`.")

        results = Results(meta={"demo": True, "scenario": cfg.scenario.name, "seed": seed, "quick": quick})
        controllers: list[tuple[str, Any]] = [("se3", None), ("se3_dob", OBSERVER)]
        controllers += [("residual", policy_path)] if policy_path is not None else []
        shared = shared_settings(policy_path)
        jobs = [(name, _policy_config(cfg, shared, learned=ppath not in (None, OBSERVER)), ppath)
                for name, ppath in controllers]
        t0 = stage("print " + " + ".join(name for name, _ in controllers)
                   + (f" ({min(workers, len(jobs))} processes)" if workers > 1 and len(jobs) > 1 else ""))
        shown = "residual" if policy_path is not None else "se3"
        prints = _run_prints(jobs, plan_dir, root, seed, progress, workers, shown)
        for name, fp in prints.items():
            whole = fp.metrics["whole"]
            results.add(name, cfg.scenario.name, seed, {**whole, "crashes": float(whole["crashes"])})
            times[f"print {name}"] = fp.wall_seconds
            stages.update(1)
        times["fleet prints"] = time.perf_counter() - t0
        if policy_path is None:
            stages.update(1)
            index.skip("residual fleet print", "no policy given")

        t0 = stage("report")
        write_tables(results, root, reference="se3")
        plot_controller_bars(results, root / "rms.png")
        shutil.copyfile(prints[shown].out_dir / "final.png", root / "final.png")
        track_chunk = int(plan.chunks[0].id)
        traces = {}
        for name, fp in prints.items():
            sel = (fp.bead_chunk == track_chunk) & np.isfinite(fp.bead_deviation)
            traces[name] = (fp.bead_time[sel], fp.bead_deviation[sel])
        if any(len(t) for t, _ in traces.values()):
            plot_tracking(traces, root / "tracking.png", bead_width_m=cfg.slicer.bead_width,
                          title=f"bead deviation from the G-code, chunk {track_chunk}, {cfg.scenario.name}",
                          ylabel="bead deviation from the plan (mm)")
        quality = {name: (fp.bead_centre, fp.bead_deviation, fp.bead_unsupported) for name, fp in prints.items()}
        if any(len(c) for c, _, _ in quality.values()):
            labels = {name: f"{name}: RMS {fp.metrics['whole']['rms_mm']:.2f} mm,\n"
                            f"{100 * fp.metrics['whole']['unsupported']:.1f} % of the material unsupported"
                      for name, fp in prints.items()}
            plot_print_quality(quality, root / "quality.png", labels=labels,
                               title=f"the dome printed by the fleet, {cfg.scenario.name}")
        for name, fp in prints.items():
            w = fp.metrics["whole"]
            index.headline[f"RMS deviation, {name}"] = (f"{w['rms_mm']:.2f} mm (within 1 mm {w['within_1mm']:.2f},"
                                                        f" unsupported {w['unsupported']:.3f})")
        capped = " (quick: capped)" if quick else ""
        index.headline["simulated print"] = f"{prints['se3'].sim_seconds / 60:.1f} min{capped}"
        index.add("final.png", "Printed result", f"Beads coloured by chunk ({shown} controller); the beads are in"
                  f" `print_{shown}/beads.ply`.")
        index.add("tracking.png", "Tracking", "Deviation of each bead from the planned extrusion against time.")
        index.add("quality.png", "Print quality", "Every bead coloured by its deviation from the planned move it was"
                  " meant to be; red: material that found no support and fell (an overhang printed over nothing).")
        index.add("results.md", "Metrics", "Whole-print metrics of each fleet print (`results.json`, `results.csv`).")
        index.add("rms.png", "RMS deviation by controller")
        if HELD_OUT_RESULTS.is_file():
            shutil.copyfile(HELD_OUT_RESULTS, root / "evaluation.md")
            index.add("evaluation.md", "Held-out evaluation",
                      "`baselines/evaluate.py` on 10 held-out seeds (10 s windows of the G-code), the shipped"
                      " policy against the classical controllers (copied from `baselines/results/`).")
        done("report", t0)
    finally:
        stages.close()
        index.notes.append("Stage wall times: " + ", ".join(f"{k} {v:.0f} s" for k, v in times.items()))
        report = write_report(root, index)
    return DemoResult(out_dir=root, report=report, headline=dict(index.headline), stage_seconds=times)
