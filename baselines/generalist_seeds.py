"""The generalist policy's training seeds: each run's held-out curve, its chosen checkpoint, the spread.

    python baselines/generalist_seeds.py RUN0 RUN1 RUN2 --out baselines/results/generalist
    python baselines/generalist_seeds.py RUN0 RUN1 RUN2 --out baselines/results/generalist_tick \
        --select-seeds 30000-30009 --ship aerial_print_env/data/policies/residual_ppo_generalist

Each RUN is a ``train_residual.py`` folder of ``baselines/configs/ppo_generalist*.yaml`` (its
``target.csv``: the held-out checks on seeds 20000-20003 in ``disturbed``, against the zero
residual: the run's base, ``se3_fob`` on the force-observer base of ``ppo_generalist.yaml``,
``se3_fob_tick`` on the per-tick one of ``ppo_generalist_tick.yaml``). A run's policy is its
checkpoint with the lowest held-out ratio (the earliest of equals); with ``--select-seeds`` it is
chosen instead on the evaluation protocol itself (every scenario, 10 s windows) flown on those
held-out seeds, by its worst scenario ratio to the best classical controller there, coverage
nowhere below SE(3)'s (``select_on_protocol``). Either way the evaluation's seeds 1000-1009 never
choose it. The held-out checks are also flown by ``se3``, ``se3_dob`` and ``se3_fob`` (the same
windows and worlds), so the curve shows the policy against all of them and its base. Writes
``seeds.md`` (per run: checks, the choice, wall time and steps/s) and ``curve.png``; ``--ship``
copies a chosen checkpoint (``.zip``, ``.vecnormalize.pkl``, ``.residual.json``) to the given stem:
the first run's, or with ``--select-seeds`` the one with the lowest worst ratio; ``--also POLICY``
flies a saved policy (the one shipped, say) on the same held-out checks, to compare it with the runs.
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np


def read_checks(run: Path) -> list[dict[str, float]]:
    """The run's held-out checks (``target.csv``) as rows of floats."""
    with (run / "target.csv").open() as fh:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(fh)]
    if not rows:
        raise ValueError(f"{run / 'target.csv'} holds no check")
    return rows


def chosen(run: Path, rows: list[dict[str, float]]) -> tuple[dict[str, float], Path]:
    """The check with the lowest finite ratio whose policy is saved, and its zip: a check of the final
    policy (``final`` 1) is ``policy.zip``; any other is the checkpoint of exactly its steps (in a
    target.csv written before the ``final`` column, the last check may stand for ``policy.zip``)."""
    from aerial_print_env.evaluation.policy import checkpoint_path

    marked = any("final" in r for r in rows)
    last = int(max(r["timesteps"] for r in rows))
    for r in sorted((r for r in rows if np.isfinite(r["rms_ratio"])), key=lambda r: (r["rms_ratio"], r["timesteps"])):
        steps = int(r["timesteps"])
        ckpt = checkpoint_path(run, steps)
        if marked:
            path = run / "policy.zip" if r.get("final", 0.0) > 0.5 else ckpt
        else:  # an older target.csv: its last check stands for policy.zip when no checkpoint has its steps
            path = ckpt if ckpt.is_file() or steps != last else run / "policy.zip"
        if path.is_file():
            return r, path
    raise ValueError(f"{run}: no held-out check with a finite ratio has its policy saved (checkpoint_freq"
                     " should equal target_freq, both multiples of the number of envs)")


def check_of(rows: list[dict[str, float]], picked: dict[str, float], default: dict[str, float]) -> dict[str, float]:
    """The training check of a protocol pick: the row of its steps and kind (``final``: ``policy.zip``,
    whose steps a last checkpoint may share); an older target.csv without ``final`` matches by steps."""
    same = [r for r in rows if int(r["timesteps"]) == int(picked["timesteps"])]
    return next((r for r in same if r.get("final", picked["final"]) == picked["final"]), same[0] if same else default)


def stats_of(zip_path: Path) -> Path:
    """The normalisation statistics saved with a checkpoint or a final policy."""
    from aerial_print_env.evaluation.policy import CHECKPOINT_PREFIX, checkpoint_steps

    if zip_path.parent.name == "checkpoints":
        return zip_path.with_name(f"{CHECKPOINT_PREFIX}_vecnormalize_{checkpoint_steps(zip_path)}_steps.pkl")
    return zip_path.with_name(zip_path.stem + ".vecnormalize.pkl")


def load_run_config(run: Path) -> Any:
    """The run's saved training config (``config.yaml``)."""
    from aerial_print_env.training.config import load_train_config

    return load_train_config(run / "config.yaml")


def mean_rms_on_checks(cfg: Any, env_over: dict, actor_of: Any) -> float:
    """Mean RMS (mm) on the held-out episodes of the run's config ``cfg`` (``target_seeds`` in its
    ``target_scenario``), the env's settings with ``env_over`` laid over them, flown by the actor
    ``actor_of(env)`` gives."""
    from aerial_print_env.evaluation.runner import run_episode
    from aerial_print_env.training.train import default_env_factory

    over = dict(cfg.env_kwargs.get("overrides") or {})
    over["env"] = {**(over.get("env") or {}), **env_over}
    env = default_env_factory(cfg, {"overrides": over})()
    act = actor_of(env)
    options = {"scenario": cfg.target_scenario} if cfg.target_scenario else None
    rms = float(np.mean([run_episode(env, act, s, options=options)["rms_mm"] for s in cfg.target_seeds]))
    env.close()
    return rms


def classical_on_checks(cfg: Any) -> dict[str, float]:
    """Mean RMS (mm) of the run's base first, then ``se3_fob``, ``se3_dob`` and ``se3`` (those that
    are not the base) on the held-out episodes of the run's config ``cfg``."""
    from aerial_print_env.evaluation.controllers import base_controller, zero_actor

    base = base_controller(cfg.env_kwargs)
    others = {"se3_fob": {"residual_base": "force_observer"},
              "se3_dob": {"residual_base": "observer", "error_filter_reference": "commanded"},
              "se3": {"residual_base": "none", "error_filter_reference": "commanded"}}
    laws = {base: {}, **{k: v for k, v in others.items() if k != base}}
    return {name: mean_rms_on_checks(cfg, env_over, lambda env: zero_actor(env.action_space))
            for name, env_over in laws.items()}


def policy_on_checks(cfg: Any, policy: Path) -> float:
    """Mean RMS (mm) of a saved policy (its own env settings) on the held-out episodes of the run's config."""
    from aerial_print_env.evaluation.policy import load_policy, policy_env_overrides, scales_path, stats_path

    for need in (stats_path(policy), scales_path(policy)):
        if not need.is_file():  # its statistics and settings must lie beside it (a checkpoint: its run's)
            raise FileNotFoundError(f"--also {policy}: no {need.name} beside it (its statistics and settings)")
    return mean_rms_on_checks(cfg, policy_env_overrides(policy), lambda env: load_policy(policy))


def select_on_protocol(run: Path, final: int, seeds: list[int], out_csv: Path, classical_runs: dict,
                       workers: int = 2) -> tuple[dict[str, float], Path]:
    """The run's policy chosen on the evaluation protocol (``baselines/configs/eval.yaml``: its scenarios
    and windows) flown on held-out ``seeds`` (never the evaluation's 1000-1009): every checkpoint and
    ``policy.zip`` against every classical controller; the one whose worst scenario ratio of mean RMS
    to that scenario's best classical controller is lowest, among those whose coverage is nowhere
    below ``se3``'s when there are such (the earliest of equals). Every candidate's ratios go to
    ``out_csv``. ``final``: the steps of ``policy.zip``; ``classical_runs`` caches the classical
    controllers' evaluation by the candidates' settings (the runs of one config share it). Returns the
    chosen one's row (``rms_ratio``: its worst ratio) and its zip."""
    import tempfile

    from aerial_print_env.data import EVAL_CONFIG
    from aerial_print_env.evaluation.config import load_eval_config
    from aerial_print_env.evaluation.controllers import ControllerSpec, classical_controllers
    from aerial_print_env.evaluation.policy import CHECKPOINT_PREFIX, checkpoint_steps
    from aerial_print_env.evaluation.runner import GymEnvMaker, evaluate, shared_env_settings

    classical = classical_controllers()
    steps_of = {checkpoint_steps(c): c for c in (run / "checkpoints").glob(f"{CHECKPOINT_PREFIX}_*_steps.zip")}
    candidates = sorted(steps_of.items()) + [(final, run / "policy.zip")]
    specs = [ControllerSpec(f"policy_{i}", policy=str(path)) for i, (_, path) in enumerate(candidates)]
    cfg = load_eval_config(EVAL_CONFIG, {"seeds": list(seeds), "workers": workers})
    # the classical controllers in the candidates' settings (one run's: they share them), as the
    # evaluation flies them beside a policy
    shared = shared_env_settings(specs)
    with tempfile.TemporaryDirectory() as tmp:  # one candidate at a time: each run's envs are freed with it
        key = json.dumps(shared, sort_keys=True)
        if key not in classical_runs:
            classical_runs[key] = evaluate(classical, cfg, tmp, maker=GymEnvMaker(cfg.env_id, cfg.env_kwargs, shared),
                                           progress=False)
        ref = classical_runs[key]
        got = {spec.name: evaluate([spec], cfg, tmp, progress=False) for spec in specs}
    scenarios = ref.scenarios
    best = {sc: min(ref.mean(c.name, sc, "rms_mm") for c in classical) for sc in scenarios}
    se3_coverage = {sc: ref.mean("se3", sc, "coverage") for sc in scenarios}
    rows = []
    for spec, (steps, path) in zip(specs, candidates):
        row = {"timesteps": float(steps), "final": float(path.name == "policy.zip")}
        res = got[spec.name]
        for sc in scenarios:
            row[f"ratio_{sc}"] = res.mean(spec.name, sc, "rms_mm") / best[sc]
            row[f"coverage_vs_se3_{sc}"] = res.mean(spec.name, sc, "coverage") - se3_coverage[sc]
        row["rms_ratio"] = max(row[f"ratio_{sc}"] for sc in scenarios)
        row["keeps_coverage"] = float(all(row[f"coverage_vs_se3_{sc}"] >= -1e-9 for sc in scenarios))
        rows.append((row, path))
    with out_csv.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(rows[0][0]))
        for row, _ in rows:
            w.writerow([str(int(v)) if k in ("timesteps", "final", "keeps_coverage") else f"{v:.6g}"
                        for k, v in row.items()])
    return pick_by_worst(rows)


def pick_by_worst(rows: list[tuple[dict[str, float], Path]]) -> tuple[dict[str, float], Path]:
    """Of (row, zip) candidates, the one with the lowest worst ratio (``rms_ratio``) among those that
    keep coverage (``keeps_coverage`` 1), or among all when none does; the earliest of equals."""
    pool = [r for r in rows if r[0]["keeps_coverage"] > 0.5] or rows
    return min(pool, key=lambda r: (r[0]["rms_ratio"], r[0]["timesteps"]))


def plot(runs: list[tuple[str, list[dict[str, float]]]], laws: dict[str, float], path: Path) -> None:
    """The held-out RMS of each run against steps, with the classical controllers' as lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from aerial_print_env.figures import save_figure

    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    for label, rows in runs:
        ax.plot([r["timesteps"] for r in rows], [r["rms_mm"] for r in rows], marker=".", label=label)
    for (name, rms), style in zip(laws.items(), ("--", "-.", ":", (0, (1, 4)))):
        ax.axhline(rms, color="0.3", ls=style, lw=1, label=f"{name} {rms:.2f} mm")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("held-out bead RMS, mm")
    ax.set_title("generalist residual PPO: held-out checks in disturbed (seeds 20000-20003)", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    save_figure(fig, path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path, help="train_residual.py run folders, one per seed")
    p.add_argument("--out", type=Path, required=True, help="folder for seeds.md and curve.png")
    p.add_argument("--ship", type=Path, default=None,
                   help="copy the first run's chosen policy to this stem (with --select-seeds: the run's whose"
                        " chosen policy has the lowest worst ratio)")
    p.add_argument("--select-seeds", default=None, metavar="A-B",
                   help="choose each run's policy on the evaluation protocol flown on these held-out seeds (e.g."
                        " 30000-30009; the worst scenario ratio to the base, no coverage below se3's;"
                        " select_<run>.csv) instead of on its training check")
    p.add_argument("--also", type=Path, action="append", default=[],
                   help="a saved policy (.zip) to fly on the same held-out episodes, e.g. the shipped one")
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    from aerial_print_env.evaluation.cli_args import parse_seeds
    from aerial_print_env.evaluation.policy import scales_path

    configs = [load_run_config(run) for run in args.runs]
    select_seeds = parse_seeds(args.select_seeds) if args.select_seeds else None
    laws = classical_on_checks(configs[0])
    base = next(iter(laws))
    lines = [f"_`python baselines/generalist_seeds.py {' '.join(sys.argv[1:] if argv is None else argv)}`,"
             f" {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}_", "",
             "Held-out checks (seeds 20000-20003, 5 s windows in `disturbed`, the training's wind drawn"
             " per episode): " + ", ".join(f"`{k}` {v:.3f} mm" for k, v in laws.items()) + ".", "",
             "| run | seed | checks | chosen at steps | held-out RMS mm | " + " | ".join(f"vs {k}" for k in laws)
             + " | final ratio | steps | wall s | steps/s |",
             "|---|---:|---:|---:|---:|" + "---:|" * len(laws) + "---:|---:|---:|---:|"]
    runs, ratios, picks, worst = [], [], [], []
    classical_runs: dict = {}
    for run, cfg in zip(args.runs, configs):
        rows = read_checks(run)
        best, path = chosen(run, rows)
        result = json.loads((run / "train_result.json").read_text())
        if select_seeds:  # the pick on the evaluation protocol; the table's held-out RMS stays its check's
            picked, path = select_on_protocol(run, int(result["timesteps"]), select_seeds,
                                              args.out / f"select_{run.name}.csv", classical_runs)
            best = check_of(rows, picked, best)
            worst.append(picked["rms_ratio"])
        seed = int(cfg.seed)
        ratios.append(best["rms_ratio"])
        picks.append(path)
        runs.append((f"seed {seed}", rows))
        lines.append(f"| `{run}` | {seed} | {len(rows)} | {int(best['timesteps'])} | {best['rms_mm']:.3f} |"
                     + "".join(f" {best['rms_mm'] / v:.3f} |" for v in laws.values())
                     + f" {rows[-1]['rms_ratio']:.3f} |"
                     f" {result['timesteps']} | {result['wall_time_s']:.0f} | {result['steps_per_s']:.0f} |")
    lines += ["", f"Chosen checkpoints' held-out ratio to the base (`{base}`): mean {np.mean(ratios):.3f},"
              f" spread (std) {np.std(ratios):.3f}, range {min(ratios):.3f}-{max(ratios):.3f} over"
              f" {len(ratios)} seeds."]
    for policy in args.also:
        rms = policy_on_checks(configs[0], policy)
        lines.append(f"- `{policy}` on the same episodes: {rms:.3f} mm, "
                     + ", ".join(f"{rms / v:.3f} of `{k}`" for k, v in laws.items() if k != "se3") + ".")
    if worst:
        lines += ["", f"Chosen on the evaluation protocol with seeds {args.select_seeds} (`select_<run>.csv`): worst"
                  " scenario ratio to the best classical controller "
                  + ", ".join(f"{w:.3f} (`{r}`)" for w, r in zip(worst, args.runs)) + "."]
    if args.ship is not None:
        k = int(np.argmin(worst)) if worst else 0
        src = picks[k]
        stem = args.ship
        stem.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, stem.with_name(stem.name + ".zip"))
        shutil.copyfile(stats_of(src), stem.with_name(stem.name + ".vecnormalize.pkl"))
        shutil.copyfile(scales_path(src), stem.with_name(stem.name + ".residual.json"))
        lines.append(f"Shipped: `{src}` -> `{stem}.zip` (with its statistics and settings).")
    plot(runs, laws, args.out / "curve.png")
    text = "\n".join(lines) + "\n"
    (args.out / "seeds.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
