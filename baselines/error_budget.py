"""Error budget of plain SE(3): each disturbance of ``noisy`` alone, on the evaluation's seeds.

    python baselines/error_budget.py --out out/error_budget              # 10 held-out seeds, 10 s windows
    python baselines/error_budget.py --seeds 1000-1003 --workers 2

Each scenario is ``configs/nominal.yaml`` plus one part of ``configs/noisy.yaml`` (wind and gusts;
the passive arm; sensor noise, also split into position/velocity and attitude/rates/arm; motor
lag), then ``disturbed`` (all of them but the noise) and ``noisy`` itself. The falling payload
mass is in every scenario. The same evaluation as ``evaluate.py`` (``results.md`` in ``--out``)
writes the tables; the budget (bead RMS, p95 and largest deviation, material within 1 mm,
coverage per scenario) is printed and written to ``budget.md`` in ``--out``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import yaml

from aerial_print_env.config import CONFIG_DIR
from aerial_print_env.config.schema import merge, read_yaml
from aerial_print_env.evaluation.cli_args import default_config_path, parse_seeds
from aerial_print_env.evaluation.config import load_eval_config
from aerial_print_env.evaluation.controllers import ControllerSpec
from aerial_print_env.evaluation.runner import evaluate

QUIET_NOISE = {k: 0.0 for k in ("position_std", "velocity_std", "attitude_std", "angular_velocity_std",
                                "arm_angle_std")}


def budget_scenarios() -> dict[str, dict]:
    """Scenario sections: nominal plus each disturbance of ``noisy`` alone, then ``disturbed`` and ``noisy``."""
    nominal = read_yaml(CONFIG_DIR / "nominal.yaml")["scenario"]
    noisy = read_yaml(CONFIG_DIR / "noisy.yaml")["scenario"]
    noise = noisy["noise"]
    parts = {
        "wind": {"wind": noisy["wind"]},
        "arm": {"arm_mode": noisy["arm_mode"]},
        "noise": {"noise": noise},
        "noise_position": {"noise": {**QUIET_NOISE, "position_std": noise.get("position_std", 0.0),
                                     "velocity_std": noise.get("velocity_std", 0.0)}},
        "noise_attitude": {"noise": {**noise, "position_std": 0.0, "velocity_std": 0.0}},
        "motor_lag": {"motor_time_constant": noisy["motor_time_constant"]},
    }
    out = {"nominal": dict(nominal)}
    for name, part in parts.items():
        out[name] = merge(dict(nominal), part)
    out["disturbed"] = read_yaml(CONFIG_DIR / "disturbed.yaml")["scenario"]
    out["noisy"] = dict(noisy)
    for name, sc in out.items():
        sc["name"] = name
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default=None, help="evaluation seeds (default: those of baselines/configs/eval.yaml)")
    p.add_argument("--workers", type=int, default=None, help="episodes in parallel processes")
    p.add_argument("--out", type=Path, default=Path("out/error_budget"))
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    over: dict = {}
    if args.seeds:
        over["seeds"] = parse_seeds(args.seeds)
    if args.workers is not None:
        over["workers"] = args.workers
    sc_dir = args.out / "scenarios"
    sc_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, sc in budget_scenarios().items():
        path = sc_dir / f"{name}.yaml"
        path.write_text(yaml.safe_dump({"scenario": sc}, sort_keys=False))
        paths.append(str(path))
    cfg = load_eval_config(default_config_path(), {**over, "scenarios": paths})
    res = evaluate([ControllerSpec("se3")], cfg, args.out, progress=not args.no_progress)
    text = budget_table(res, len(cfg.seeds))
    (args.out / "budget.md").write_text(text + "\n")
    print(text)
    return 0


def budget_table(res: object, n_seeds: int) -> str:
    """Markdown: bead RMS, p95 and largest deviation, material within 1 mm, coverage of plain SE(3) per scenario."""
    lines = [f"| scenario (plain SE(3), {n_seeds} seeds) | RMS mm | p95 mm | max mm | within 1 mm | coverage |",
             "|---|---:|---:|---:|---:|---:|"]
    for sc in res.scenarios:
        lines.append(f"| {sc} | {res.mean('se3', sc, 'rms_mm'):.2f} | {res.mean('se3', sc, 'p95_mm'):.2f} |"
                     f" {res.mean('se3', sc, 'max_mm'):.2f} | {res.mean('se3', sc, 'within_1mm'):.3f} |"
                     f" {res.mean('se3', sc, 'coverage'):.3f} |")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
