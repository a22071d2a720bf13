"""The generalist policy's training seeds: each run's held-out curve, its chosen checkpoint, the spread.

    python baselines/generalist_seeds.py RUN0 RUN1 RUN2 --out baselines/results/generalist
    python baselines/generalist_seeds.py RUN0 RUN1 RUN2 --out baselines/results/generalist \\
        --ship baselines/policies/residual_ppo_generalist      # also copy seed RUN0's chosen checkpoint

Each RUN is a ``train_residual.py`` folder of ``baselines/configs/ppo_generalist.yaml`` (its
``target.csv``: the held-out checks on seeds 20000-20003 in ``disturbed``, against the zero
residual, which on the force-observer base is ``se3_fob``). A run's policy is its checkpoint with the
lowest held-out ratio (the earliest of equals): the evaluation's seeds 1000-1009 never choose it.
The held-out episodes are also flown by ``se3`` and ``se3_dob`` (the same windows and worlds), so
the curve shows the policy against all three. Writes ``seeds.md`` (per run: checks, best ratio and
when, wall time and steps/s) and ``curve.png``; ``--ship`` copies the first run's chosen checkpoint
(``.zip``, ``.vecnormalize.pkl``, ``.residual.json``) to the given stem; ``--also POLICY`` flies
a saved policy (the one shipped, say) on the same held-out episodes, to compare it with the runs.
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
import sys
import time
from pathlib import Path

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
    marked = any("final" in r for r in rows)
    last = int(max(r["timesteps"] for r in rows))
    for r in sorted((r for r in rows if np.isfinite(r["rms_ratio"])), key=lambda r: (r["rms_ratio"], r["timesteps"])):
        steps = int(r["timesteps"])
        ckpt = run / "checkpoints" / f"policy_{steps}_steps.zip"
        if marked:
            path = run / "policy.zip" if r.get("final", 0.0) > 0.5 else ckpt
        else:  # an older target.csv: its last check stands for policy.zip when no checkpoint has its steps
            path = ckpt if ckpt.is_file() or steps != last else run / "policy.zip"
        if path.is_file():
            return r, path
    raise ValueError(f"{run}: no held-out check with a finite ratio has its policy saved (checkpoint_freq"
                     " should equal target_freq, both multiples of the number of envs)")


def stats_of(zip_path: Path) -> Path:
    """The normalisation statistics saved with a checkpoint or a final policy."""
    if zip_path.parent.name == "checkpoints":
        steps = zip_path.stem.split("_")[1]
        return zip_path.with_name(f"policy_vecnormalize_{steps}_steps.pkl")
    return zip_path.with_name(zip_path.stem + ".vecnormalize.pkl")


def classical_on_checks(run: Path) -> dict[str, float]:
    """Mean RMS (mm) of ``se3``, ``se3_dob`` and the base (``se3_fob``) on the run's held-out episodes."""
    from aerial_print_env.evaluation.runner import run_episode
    from aerial_print_env.training.config import load_train_config
    from aerial_print_env.training.train import default_env_factory

    cfg = load_train_config(run / "config.yaml")
    laws = {"se3": {"residual_base": "none", "error_filter_reference": "commanded"},
            "se3_dob": {"residual_base": "observer", "error_filter_reference": "commanded"},
            "se3_fob": {}}
    out = {}
    for name, env_over in laws.items():
        over = dict(cfg.env_kwargs.get("overrides") or {})
        over["env"] = {**(over.get("env") or {}), **env_over}
        env = default_env_factory(cfg, {"overrides": over})()
        zero = np.zeros(env.action_space.shape, env.action_space.dtype)
        options = {"scenario": cfg.target_scenario} if cfg.target_scenario else None
        out[name] = float(np.mean([run_episode(env, lambda o: zero, s, options=options)["rms_mm"]
                                   for s in cfg.target_seeds]))
        env.close()
    return out


def policy_on_checks(run: Path, policy: Path) -> float:
    """Mean RMS (mm) of a saved policy (its own env settings) on the run's held-out episodes."""
    from aerial_print_env.evaluation.policy import load_policy, policy_env_overrides, scales_path, stats_path
    from aerial_print_env.evaluation.runner import run_episode
    from aerial_print_env.training.config import load_train_config
    from aerial_print_env.training.train import default_env_factory

    for need in (stats_path(policy), scales_path(policy)):
        if not need.is_file():  # a bare checkpoint: copy it with --ship, or name a shipped stem
            raise FileNotFoundError(f"--also {policy}: no {need.name} beside it (its statistics and settings)")
    cfg = load_train_config(run / "config.yaml")
    over = dict(cfg.env_kwargs.get("overrides") or {})
    over["env"] = {**(over.get("env") or {}), **policy_env_overrides(policy)}
    env = default_env_factory(cfg, {"overrides": over})()
    act = load_policy(policy)
    options = {"scenario": cfg.target_scenario} if cfg.target_scenario else None
    rms = float(np.mean([run_episode(env, act, s, options=options)["rms_mm"] for s in cfg.target_seeds]))
    env.close()
    return rms


def plot(runs: list[tuple[str, list[dict[str, float]]]], laws: dict[str, float], path: Path) -> None:
    """The held-out RMS of each run against steps, with the classical controllers' as lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from aerial_print_env.figures import save_figure

    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    for label, rows in runs:
        ax.plot([r["timesteps"] for r in rows], [r["rms_mm"] for r in rows], marker=".", label=label)
    for (name, rms), style in zip(laws.items(), ("--", "-.", ":")):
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
    p.add_argument("--ship", type=Path, default=None, help="copy the first run's chosen policy to this stem")
    p.add_argument("--also", type=Path, action="append", default=[],
                   help="a saved policy (.zip) to fly on the same held-out episodes, e.g. the shipped one")
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    laws = classical_on_checks(args.runs[0])
    lines = [f"_`python baselines/generalist_seeds.py {' '.join(sys.argv[1:] if argv is None else argv)}`,"
             f" {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}_", "",
             "Held-out checks (seeds 20000-20003, 5 s windows in `disturbed`, the training's wind drawn"
             " per episode): " + ", ".join(f"`{k}` {v:.3f} mm" for k, v in laws.items()) + ".", "",
             "| run | seed | checks | chosen at steps | held-out RMS mm | vs se3_fob | vs se3_dob | vs se3 |"
             " final ratio | steps | wall s | steps/s |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    runs, ratios, picks = [], [], []
    for run in args.runs:
        rows = read_checks(run)
        best, path = chosen(run, rows)
        result = json.loads((run / "train_result.json").read_text())
        seed = load_seed(run)
        ratios.append(best["rms_ratio"])
        picks.append(path)
        runs.append((f"seed {seed}", rows))
        lines.append(f"| `{run}` | {seed} | {len(rows)} | {int(best['timesteps'])} | {best['rms_mm']:.3f} |"
                     f" {best['rms_mm'] / laws['se3_fob']:.3f} | {best['rms_mm'] / laws['se3_dob']:.3f} |"
                     f" {best['rms_mm'] / laws['se3']:.3f} | {rows[-1]['rms_ratio']:.3f} |"
                     f" {result['timesteps']} | {result['wall_time_s']:.0f} | {result['steps_per_s']:.0f} |")
    lines += ["", f"Chosen checkpoints' held-out ratio to the base (`se3_fob`): mean {np.mean(ratios):.3f},"
              f" spread (std) {np.std(ratios):.3f}, range {min(ratios):.3f}-{max(ratios):.3f} over"
              f" {len(ratios)} seeds."]
    for policy in args.also:
        rms = policy_on_checks(args.runs[0], policy)
        lines.append(f"- `{policy}` on the same episodes: {rms:.3f} mm, {rms / laws['se3_fob']:.3f} of `se3_fob`,"
                     f" {rms / laws['se3_dob']:.3f} of `se3_dob`.")
    if args.ship is not None:
        src = picks[0]
        stem = args.ship
        stem.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, stem.with_name(stem.name + ".zip"))
        shutil.copyfile(stats_of(src), stem.with_name(stem.name + ".vecnormalize.pkl"))
        shutil.copyfile(args.runs[0] / "policy.residual.json", stem.with_name(stem.name + ".residual.json"))
        lines.append(f"Shipped: `{src}` -> `{stem}.zip` (with its statistics and settings).")
    plot(runs, laws, args.out / "curve.png")
    text = "\n".join(lines) + "\n"
    (args.out / "seeds.md").write_text(text)
    print(text)
    return 0


def load_seed(run: Path) -> int:
    """The run's training seed (its saved config)."""
    from aerial_print_env.training.config import load_train_config

    return int(load_train_config(run / "config.yaml").seed)


if __name__ == "__main__":
    sys.exit(main())
