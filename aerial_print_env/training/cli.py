"""Command line of ``baselines/train_residual.py``: a config file, a seed, overrides, a run folder."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Sequence

from ..config.schema import ConfigError, merge, parse_override
from .config import load_train_config


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="train_residual.py",
        description="Train a residual policy on AerialPrint-v0 with stable-baselines3"
                    " (Ctrl-C saves the latest policy).",
    )
    p.add_argument("--config", type=Path, default=None, help="training YAML (default: built-in defaults, PPO)")
    p.add_argument("--algo", choices=("ppo", "sac"), default=None, help="override the config's algorithm")
    p.add_argument("--seed", type=int, default=None, help="override the config's seed")
    p.add_argument("--timesteps", type=int, default=None, help="override total_timesteps")
    p.add_argument("--batched", type=int, default=None, metavar="N",
                   help="train on one batched vector env of N sub-envs (one MuJoCo world) instead of n_envs envs")
    p.add_argument("--procs", type=int, default=None, metavar="P",
                   help="with --batched N: P batched envs of N sub-envs, one per worker process (P * N envs)")
    p.add_argument("--multi-agent", action="store_true", help="parameter-shared training on the ParallelEnv")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override any config key, e.g. --set ppo.n_steps=256 (repeatable)")
    p.add_argument("--out", type=Path, default=None, help="run folder (default runs/<algo>-<seed>-<time>)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        overrides: dict = {}
        for text in args.overrides:
            overrides = merge(overrides, parse_override(text))
        for key, value in (("algo", args.algo), ("seed", args.seed), ("total_timesteps", args.timesteps),
                           ("batched", args.batched), ("batched_procs", args.procs)):
            if value is not None:
                overrides[key] = value
        if args.multi_agent:
            overrides["multi_agent"] = True
        cfg = load_train_config(args.config, overrides)
    except ConfigError as exc:
        print(f"train_residual: error: {exc}", file=sys.stderr)
        return 2
    from .train import train

    out = args.out or Path("runs") / f"{cfg.algo}-seed{cfg.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    envs = str(cfg.n_envs)
    if cfg.batched:
        envs = (f"one batched env of {cfg.batched}" if cfg.batched_procs == 1 else
                f"{cfg.batched_procs} processes x a batched env of {cfg.batched} = {cfg.batched_procs * cfg.batched}")
    print(f"training {cfg.algo.upper()} on {cfg.env_id} ({cfg.scenario or 'no scenario'}), "
          f"{cfg.total_timesteps} steps, {envs} envs, seed {cfg.seed} -> {out}", file=sys.stderr)
    result = train(cfg, out, progress=not args.no_progress)
    how = "interrupted" if result.interrupted else ("time limit" if result.stopped_by_time_limit else "done")
    print(f"{how}: {result.timesteps} steps in {result.wall_time_s:.0f} s ({result.steps_per_s:.0f} steps/s);"
          f" policy: {result.policy_path}", file=sys.stderr)
    if result.last_eval_mean_reward is not None:
        print(f"last periodic evaluation: mean return {result.last_eval_mean_reward:.3g}", file=sys.stderr)
    return 130 if result.interrupted else 0
