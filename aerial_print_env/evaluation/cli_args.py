"""The evaluation's command-line arguments, shared by ``aerial-print evaluate`` and ``baselines/evaluate.py``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ..config.schema import ConfigError, merge
from ..config.schema import parse_override
from .config import EvalConfig, load_eval_config
from .controllers import ControllerSpec, classical_controllers
from .scenarios import ALL_SCENARIOS, SCENARIOS


def parse_seeds(text: str) -> list[int]:
    """``"1000-1009"`` or ``"1,5,9"`` (or a mix, ``"1-3,7"``) -> a list of seeds."""
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        try:
            if "-" in part[1:]:
                lo, hi = part.split("-", 1)
                a, b = int(lo), int(hi)
                if b < a:
                    raise ValueError
                seeds.extend(range(a, b + 1))
            else:
                seeds.append(int(part))
        except ValueError:
            raise ConfigError(f"seeds must look like 1000-1009 or 1,2,3, got {text!r}") from None
    return seeds


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The evaluation's options on parser ``p``."""
    p.add_argument("--config", type=Path, default=None,
                   help="evaluation YAML (default: the packaged protocol, baselines/configs/eval.yaml)")
    p.add_argument("--scenario", action="append", default=None, metavar="NAME",
                   help=f"scenario ({', '.join(ALL_SCENARIOS)}: configs/NAME.yaml, or a YAML path); repeatable;"
                        f" default {', '.join(SCENARIOS)}")
    p.add_argument("--seeds", type=str, default=None, help="evaluation seeds, e.g. 1000-1009")
    p.add_argument("--policy", action="append", default=[], metavar="PATH",
                   help="a trained residual policy (SB3 .zip with its .vecnormalize.pkl, or a run folder; 'default':"
                        " the shipped one); repeatable")
    p.add_argument("--ki", type=float, default=None, help="integral gain of the se3_integral controller")
    p.add_argument("--no-integral", action="store_true", help="leave out the se3_integral controller")
    p.add_argument("--no-observer", action="store_true",
                   help="leave out the observer controllers (se3_dob, se3_fob, se3_fob_tick)")
    p.add_argument("--workers", type=int, default=None, help="episodes in parallel processes (default from config)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override an evaluation config key, e.g. --set env_kwargs.overrides.env.max_episode_s=20")
    p.add_argument("--out", type=Path, default=Path("out/evaluate"), help="output folder (default out/evaluate)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def default_config_path() -> Path | None:
    """The packaged evaluation protocol (``baselines/configs/eval.yaml`` in a checkout links to it)."""
    from ..data import EVAL_CONFIG

    return EVAL_CONFIG if EVAL_CONFIG.is_file() else None


def config_from_args(args: argparse.Namespace) -> EvalConfig:
    """The EvalConfig from the file and the command-line overrides."""
    overrides: dict[str, Any] = {}
    for text in args.overrides:
        overrides = merge(overrides, parse_override(text))
    if args.scenario:
        overrides["scenarios"] = list(args.scenario)
    if args.seeds:
        overrides["seeds"] = parse_seeds(args.seeds)
    if args.ki is not None:
        overrides["ki"] = args.ki
    if args.workers is not None:
        overrides["workers"] = args.workers
    return load_eval_config(args.config or default_config_path(), overrides)


def controllers_from_args(args: argparse.Namespace, cfg: EvalConfig) -> list[ControllerSpec]:
    """se3, se3_integral (unless --no-integral), se3_dob, se3_fob and se3_fob_tick (unless
    --no-observer) and one ``residual`` per --policy."""
    specs = classical_controllers(cfg.ki)
    if args.no_integral:
        specs = [s for s in specs if s.name != "se3_integral"]
    if getattr(args, "no_observer", False):
        specs = [s for s in specs if not s.observer]
    for i, path in enumerate(args.policy):
        from .policy import resolve_policy_path

        resolve_policy_path(path)
        specs.append(ControllerSpec("residual" if len(args.policy) == 1 else f"residual_{i}", policy=str(path)))
    return specs


def run_from_args(args: argparse.Namespace) -> int:
    """Run the evaluation the arguments describe and print the Markdown table."""
    from .runner import evaluate

    cfg = config_from_args(args)
    specs = controllers_from_args(args, cfg)
    print(f"evaluating {', '.join(s.name for s in specs)} on {', '.join(cfg.scenarios)} over "
          f"{len(cfg.seeds)} seeds -> {args.out}", file=sys.stderr)
    evaluate(specs, cfg, args.out, progress=not args.no_progress)
    print((args.out / "results.md").read_text())
    return 0
