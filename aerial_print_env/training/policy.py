"""A trained residual policy on disk: an SB3 zip plus its observation-normalisation statistics.

``policy.zip`` sits beside ``policy.vecnormalize.pkl`` (the pickled ``VecNormalize`` without its
environments); :func:`load_policy` turns the pair into a callable from raw observations to
deterministic actions, so the evaluation needs neither the training envs nor SB3's VecEnv.
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

ALGOS = ("ppo", "sac")
RESIDUAL_KEYS = ("residual_acceleration", "residual_position")  # what an action of +-1 means: saved with a policy


def stats_path(policy_path: str | Path) -> Path:
    """Where the normalisation statistics of ``policy_path`` (a ``.zip``) live."""
    p = Path(policy_path)
    stem = p.name[: -len(".zip")] if p.name.endswith(".zip") else p.name
    return p.with_name(stem + ".vecnormalize.pkl")


def scales_path(policy_path: str | Path) -> Path:
    """Where the residual scales ``policy_path`` was trained with live (``<stem>.residual.json``)."""
    p = Path(policy_path)
    stem = p.name[: -len(".zip")] if p.name.endswith(".zip") else p.name
    return p.with_name(stem + ".residual.json")


def policy_env_overrides(policy_path: str | Path) -> dict[str, float]:
    """The ``env`` settings (residual scales) a saved policy acts in; {} when none were saved with it."""
    import json

    path = scales_path(resolve_policy_path(policy_path))
    if not path.is_file():
        return {}
    data = json.loads(path.read_text())
    return {k: float(data[k]) for k in RESIDUAL_KEYS if k in data}


def resolve_policy_path(path: str | Path) -> Path:
    """A policy zip from a file or a run folder (``DIR/policy.zip``); a clear error if missing."""
    p = Path(path)
    if p.is_dir():
        p = p / "policy.zip"
    elif p.suffix != ".zip" and p.with_suffix(".zip").is_file():
        p = p.with_suffix(".zip")
    if not p.is_file():
        raise FileNotFoundError(f"no policy at {str(path)!r} (expected an SB3 .zip or a run folder with policy.zip)")
    return p


def save_policy(model: Any, vec_normalize: Any | None, path: str | Path,
                residual_scales: dict[str, float] | None = None) -> Path:
    """Save the SB3 model to ``path`` (.zip) and, if given, its VecNormalize stats and residual scales beside it."""
    import json

    p = Path(path)
    if p.suffix != ".zip":
        p = p.with_suffix(".zip")
    p.parent.mkdir(parents=True, exist_ok=True)
    model.save(p)
    if vec_normalize is not None:
        vec_normalize.save(stats_path(p))
    if residual_scales:
        scales_path(p).write_text(json.dumps({k: float(v) for k, v in residual_scales.items()}, indent=2) + "\n")
    return p


def _algo_class(algo: str) -> Any:
    from stable_baselines3 import PPO, SAC

    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r} (known: {', '.join(ALGOS)})")
    return {"ppo": PPO, "sac": SAC}[algo]


def _detect_algo(zip_path: Path) -> str:
    """Read the algorithm from the zip's saved policy class name."""
    import zipfile

    with zipfile.ZipFile(zip_path) as zf:
        data = zf.read("data").decode()
    if "stable_baselines3.sac" in data:
        return "sac"
    if "ActorCriticPolicy" in data or "stable_baselines3.common.policies" in data:
        return "ppo"
    raise ValueError(f"cannot tell the algorithm of the policy {str(zip_path)!r} (neither PPO nor SAC)")


@dataclass
class ResidualPolicy:
    """A loaded policy: ``policy(obs)`` -> deterministic action for one observation or a batch."""

    model: Any
    obs_rms: Any | None
    clip_obs: float
    epsilon: float
    path: Path

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self.obs_rms is None:
            return obs
        return np.clip((obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon),
                       -self.clip_obs, self.clip_obs).astype(np.float32)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        action, _ = self.model.predict(self.normalize(obs), deterministic=True)
        return np.asarray(action, dtype=np.float32)

    @property
    def observation_space(self) -> Any:
        return self.model.observation_space

    @property
    def action_space(self) -> Any:
        return self.model.action_space


def load_policy(path: str | Path, algo: str | None = None, device: str = "cpu") -> ResidualPolicy:
    """Load a saved policy (and its stats, if present) for evaluation."""
    zip_path = resolve_policy_path(path)
    cls = _algo_class(algo or _detect_algo(zip_path))
    model = cls.load(zip_path, device=device)
    obs_rms, clip_obs, eps = None, 10.0, 1e-8
    stats = stats_path(zip_path)
    if stats.is_file():
        with stats.open("rb") as fh:
            vecnorm = pickle.load(fh)
        if getattr(vecnorm, "norm_obs", False):
            obs_rms, clip_obs, eps = vecnorm.obs_rms, float(vecnorm.clip_obs), float(vecnorm.epsilon)
    return ResidualPolicy(model=model, obs_rms=obs_rms, clip_obs=clip_obs, epsilon=eps, path=zip_path)
