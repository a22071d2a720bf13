"""The package's own data: named configs and scenarios, the evaluation protocol, the shipped policy.

Found with :mod:`importlib.resources`, so that a plain wheel install (not only an editable one
from a checkout) has them, from any folder. The checkout's ``configs/``, ``baselines/configs/eval.yaml``
and ``baselines/policies/`` are links to these files. A leaf of the package: it imports nothing of ours.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

#: the package's data folder (a real folder: wheels install unzipped)
DATA_DIR = Path(str(files(__name__)))
#: named configs and scenarios, ``<name>.yaml``
CONFIG_DIR = DATA_DIR / "configs"
#: the evaluation protocol of ``aerial-print evaluate`` and ``baselines/evaluate.py``
EVAL_CONFIG = DATA_DIR / "eval.yaml"
#: the shipped residual policy (SB3 zip; its VecNormalize statistics and env settings beside it)
SHIPPED_POLICY = DATA_DIR / "policies" / "residual_ppo_generalist.zip"
#: the held-out evaluation of the shipped policy against the classical controllers (``results.md``)
HELD_OUT_RESULTS = DATA_DIR / "evaluation.md"
#: names that ``--policy`` accepts for the shipped policy
SHIPPED_POLICY_NAMES = ("default", "shipped")


def named_config(name: str) -> Path | None:
    """The packaged config ``<name>.yaml`` (``dome``, ``disturbed``, ...), or None if there is none."""
    path = CONFIG_DIR / f"{name}.yaml"
    return path if path.is_file() else None


def config_names() -> list[str]:
    """The names of the packaged configs."""
    return sorted(p.stem for p in CONFIG_DIR.glob("*.yaml")) if CONFIG_DIR.is_dir() else []
