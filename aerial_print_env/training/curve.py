"""The training curve of a run folder: training and evaluation returns, the held-out RMS ratio."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..evaluation.controllers import base_controller
from ..figures import save_figure


def read_progress(csv_path: str | Path) -> dict[str, np.ndarray]:
    """SB3's progress.csv as columns of floats (missing entries NaN)."""
    with Path(csv_path).open() as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ValueError(f"{csv_path} holds no logged row")
    keys = rows[0].keys()
    return {k: np.array([float(r[k]) if r.get(k) not in (None, "") else math.nan for r in rows]) for k in keys}


def _target_reference(run: Path) -> tuple[float, str]:
    """The run's target ratio and the controller its checks compare with (its config.yaml; else 0.8, SE(3))."""
    import yaml

    from ..config.schema import ConfigError, read_yaml

    try:
        cfg = read_yaml(run / "config.yaml")
    except (ConfigError, OSError, yaml.YAMLError):  # no run config (a folder of another kind)
        return 0.8, "SE(3)"
    base = base_controller(cfg.get("env_kwargs") or {})
    return float(cfg.get("target_goal", 0.8)), "SE(3)" if base == "se3" else base


def plot_training_curve(run_dir: str | Path, path: str | Path) -> Path:
    """Mean training-episode return, and the periodic evaluation's, against environment steps."""
    run = Path(run_dir)
    cols = read_progress(run / "progress.csv")
    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    steps = cols.get("time/total_timesteps")
    if steps is not None and "rollout/ep_rew_mean" in cols:
        ok = np.isfinite(cols["rollout/ep_rew_mean"]) & np.isfinite(steps)
        ax.plot(steps[ok], cols["rollout/ep_rew_mean"][ok], label="training episodes")
    evals = run / "eval" / "evaluations.npz"
    if evals.is_file():
        data = np.load(evals)
        r = data["results"]
        ax.errorbar(data["timesteps"], r.mean(axis=1), yerr=r.std(axis=1), fmt="o-", ms=3, capsize=2,
                    label="periodic evaluation")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("episode return")
    ax.grid(alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    target = run / "target.csv"
    if target.is_file():
        rows = list(csv.DictReader(target.open()))
        if rows:
            goal, base = _target_reference(run)
            ax2 = ax.twinx()
            line, = ax2.plot([float(r["timesteps"]) for r in rows], [float(r["rms_ratio"]) for r in rows], "s--",
                             color="tab:red", ms=4, label=f"RMS policy / {base}, held-out seeds")
            ax2.axhline(goal, color="tab:red", lw=0.7, ls=":")
            ax2.set_ylabel(f"RMS ratio (target {goal:g})", color="tab:red")
            handles.append(line)
            labels.append(line.get_label())
    ax.legend(handles, labels, frameon=False, fontsize=8, loc="center right")
    return save_figure(fig, path, dpi=130)
