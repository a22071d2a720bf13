r"""Compare a training run with a committed one: its held-out target checks and a checkpoint's weights.

    python benchmarks/bench_training.py --config baselines/configs/ppo_generalist_tick.yaml --to-target \
        --seed 1 --run /tmp/s1
    python benchmarks/training_compare.py /tmp/s1 baselines/results/generalist_tick/target_tick_s1.csv \
        --checkpoint 261120 --policy aerial_print_env/data/policies/residual_ppo_generalist.zip

Every row of the run's ``target.csv`` must equal the committed file's, but for the wall time
(``wall_s``); with ``--checkpoint STEPS`` the run's ``checkpoints/policy_STEPS_steps.zip`` must
hold the same network and optimiser state as ``--policy`` (the zips' ``policy.pth`` and
``policy.optimizer.pth``, byte for byte; their ``data`` member records paths and dates). Prints what it
compared and exits 1 if anything differs: a seeded run repeats itself (on a machine whose numpy
rounds as the committed run's did).
"""

from __future__ import annotations

import argparse
import csv
import sys
import zipfile
from pathlib import Path

from aerial_print_env.evaluation.policy import checkpoint_path

WEIGHTS = ("policy.pth", "policy.optimizer.pth")  #: the zip members that hold the trained state


def check_rows(run_csv: Path, committed_csv: Path) -> list[str]:
    """The differences between two target.csv files, wall times aside (empty: the same checks)."""
    def rows(path: Path) -> list[dict]:
        with path.open() as f:
            return [{k: v for k, v in row.items() if k != "wall_s"} for row in csv.DictReader(f)]

    mine, theirs = rows(run_csv), rows(committed_csv)
    out = [f"{len(mine)} checks in the run, {len(theirs)} committed"] if len(mine) != len(theirs) else []
    out += [f"check {i} (steps {a.get('timesteps')}): {a} != {b}"
            for i, (a, b) in enumerate(zip(mine, theirs)) if a != b]
    return out


def check_weights(checkpoint: Path, policy: Path) -> list[str]:
    """The trained-state members in which two SB3 zips differ (empty: the same network)."""
    with zipfile.ZipFile(checkpoint) as a, zipfile.ZipFile(policy) as b:
        return [f"{name} differs" for name in WEIGHTS if a.read(name) != b.read(name)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="the run folder (bench_training.py --run / train_residual.py --out)")
    ap.add_argument("committed", type=Path, help="the committed target.csv of the same seed and recipe")
    ap.add_argument("--checkpoint", type=int, help="steps of the run's checkpoint to compare with --policy")
    ap.add_argument("--policy", type=Path, help="the committed policy zip that checkpoint must equal")
    args = ap.parse_args(argv)
    if (args.checkpoint is None) != (args.policy is None):
        ap.error("--checkpoint and --policy go together: the run's checkpoint and the policy it must equal")
    zip_path = checkpoint_path(args.run, args.checkpoint) if args.checkpoint is not None else None
    missing = [p for p in (args.run / "target.csv", args.committed) if not p.is_file()]
    if zip_path is not None:
        missing += [p for p in (zip_path, args.policy) if not p.is_file()]
    if missing:
        print("missing: " + ", ".join(map(str, missing)))
        return 1
    bad = check_rows(args.run / "target.csv", args.committed)
    print(f"target checks: {args.run / 'target.csv'} against {args.committed}: "
          + ("the same, wall times aside" if not bad else f"{len(bad)} difference(s)"))
    if zip_path is not None:
        diff = check_weights(zip_path, args.policy)
        print(f"weights: {zip_path} against {args.policy}: " + ("the same" if not diff else ", ".join(diff)))
        bad += diff
    for line in bad:
        print("  " + line)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
