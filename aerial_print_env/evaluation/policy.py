"""A trained residual policy on disk: an SB3 zip plus its observation-normalisation statistics.

``policy.zip`` sits beside ``policy.vecnormalize.pkl`` (the pickled ``VecNormalize`` without its
environments); :func:`load_policy` turns the pair into a callable from raw observations to
deterministic actions, so the evaluation needs neither the training envs nor SB3's VecEnv.
"""

from __future__ import annotations

import pickle
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

ALGOS = ("ppo", "sac")
RESIDUAL_KEYS = ("residual_acceleration", "residual_position")  # what an action of +-1 means: saved with a policy
# what the policy's action is added to and how it is smoothed: saved with it, applied to it alone (the
# classical controllers compared with it fly their own law, unfiltered: envs.action_shaping)
POLICY_ONLY_KEYS = ("residual_base", "residual_filter_s")
# what the policy observes beyond the base fields (and at which rate): saved with it too
OBSERVATION_KEYS = ("policy_rate_hz", "lookahead_points", "lookahead_dt", "error_filter_s", "error_filter_reference",
                    "observe_previous_action", "observe_disturbance")
POLICY_ENV_KEYS = RESIDUAL_KEYS + POLICY_ONLY_KEYS + OBSERVATION_KEYS


def classical_settings(shared: Mapping[str, Any]) -> dict[str, Any]:
    """The shared env settings a classical controller flies in: the policy's, less what applies to
    the policy alone (its base law and residual filter, :data:`POLICY_ONLY_KEYS`)."""
    return {k: v for k, v in shared.items() if k not in POLICY_ONLY_KEYS}


#: a training run's checkpoints: ``RUN/checkpoints/<prefix>_<N>_steps.zip`` (SB3's CheckpointCallback)
CHECKPOINT_PREFIX = "policy"
#: the key of a policy's ``.residual.json`` that says whether it trained on normalised observations
NORMALISED_KEY = "normalised_observations"
_STEPS = re.compile(r"(.+)_(\d+)_steps")


def checkpoint_path(run: str | Path, steps: int) -> Path:
    """The checkpoint a training run saved at ``steps`` environment steps."""
    return Path(run) / "checkpoints" / f"{CHECKPOINT_PREFIX}_{int(steps)}_steps.zip"


def checkpoint_steps(path: str | Path) -> int | None:
    """The environment steps in a checkpoint's name (``<prefix>_<N>_steps.zip``), None for another name."""
    p = Path(path)
    step = _STEPS.fullmatch(p.name[: -len(".zip")] if p.name.endswith(".zip") else p.name)
    return int(step.group(2)) if step is not None else None


def stats_path(policy_path: str | Path) -> Path:
    """Where the normalisation statistics of ``policy_path`` (a ``.zip``) live: ``<stem>.vecnormalize.pkl``,
    or for a training checkpoint ``<prefix>_<N>_steps.zip`` SB3's ``<prefix>_vecnormalize_<N>_steps.pkl``."""
    p = Path(policy_path)
    stem = p.name[: -len(".zip")] if p.name.endswith(".zip") else p.name
    own = p.with_name(stem + ".vecnormalize.pkl")
    step = _STEPS.fullmatch(stem)
    if not own.is_file() and step is not None:
        sb3 = p.with_name(f"{step.group(1)}_vecnormalize_{step.group(2)}_steps.pkl")
        if sb3.is_file():
            return sb3
    return own


def scales_path(policy_path: str | Path) -> Path:
    """Where the residual scales ``policy_path`` was trained with live: ``<stem>.residual.json``, or for
    a checkpoint or best model of a run folder (``RUN/checkpoints/``, ``RUN/best/``) the run's
    ``RUN/policy.residual.json``."""
    p = Path(policy_path)
    stem = p.name[: -len(".zip")] if p.name.endswith(".zip") else p.name
    own = p.with_name(stem + ".residual.json")
    run = p.parent.parent / "policy.residual.json"
    if not own.is_file() and p.parent.name in ("checkpoints", "best") and run.is_file():
        return run
    return own


def _saved_settings(zip_path: Path, lenient: bool = False) -> dict[str, Any]:
    """A policy's ``.residual.json`` (:func:`scales_path`) as a dict; {} when none was saved (``lenient``:
    also when it cannot be read)."""
    import json

    path = scales_path(zip_path)
    if not path.is_file():
        return {}
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        if lenient:
            return {}
        raise


def policy_env_overrides(policy_path: str | Path) -> dict[str, float | int | bool]:
    """The ``env`` settings (residual scales, observation fields) a saved policy acts in; {} when none were saved."""
    data = _saved_settings(resolve_policy_path(policy_path))
    return {k: data[k] for k in POLICY_ENV_KEYS if k in data}


def resolve_policy_path(path: str | Path) -> Path:
    """A policy zip from a file or a run folder (``DIR/policy.zip``); a clear error if missing."""
    from ..data import SHIPPED_POLICY, SHIPPED_POLICY_NAMES

    if str(path) in SHIPPED_POLICY_NAMES and not Path(path).exists():
        return SHIPPED_POLICY
    p = Path(path)
    if p.is_dir():
        p = p / "policy.zip"
    elif p.suffix != ".zip" and p.with_suffix(".zip").is_file():
        p = p.with_suffix(".zip")
    if not p.is_file():
        raise FileNotFoundError(f"no policy at {str(path)!r} (expected an SB3 .zip or a run folder with policy.zip)")
    return p


def save_policy(model: Any, vec_normalize: Any | None, path: str | Path,
                residual_scales: dict[str, float | int | bool] | None = None) -> Path:
    """Save the SB3 model to ``path`` (.zip) and, if given, its VecNormalize stats and residual scales beside it."""

    p = Path(path)
    if p.suffix != ".zip":
        p = p.with_suffix(".zip")
    p.parent.mkdir(parents=True, exist_ok=True)
    model.save(p)
    if vec_normalize is not None:
        vec_normalize.save(stats_path(p))
    if residual_scales:
        write_settings(scales_path(p), residual_scales,
                       bool(vec_normalize is not None and getattr(vec_normalize, "norm_obs", False)))
    return p


def write_settings(path: str | Path, residual_scales: Mapping[str, Any], normalised: bool) -> None:
    """A policy's ``.residual.json``: the env settings it acts in, and whether it saw normalised observations."""
    import json

    Path(path).write_text(json.dumps({**dict(residual_scales), NORMALISED_KEY: bool(normalised)}, indent=2) + "\n")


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


NumpyActor = Callable[[np.ndarray], np.ndarray]


def _numpy_layers(seq: Any) -> list[tuple[str, Any]] | None:
    """A torch Sequential of Linear/Tanh/ReLU as numpy steps; None if it holds anything else."""
    import torch

    steps: list[tuple[str, Any]] = []
    for m in seq:
        if isinstance(m, torch.nn.Linear):
            steps.append(("linear", (m.weight.detach().cpu().numpy().T.astype(np.float64),
                                     m.bias.detach().cpu().numpy().astype(np.float64))))
        elif isinstance(m, torch.nn.Tanh):
            steps.append(("tanh", None))
        elif isinstance(m, torch.nn.ReLU):
            steps.append(("relu", None))
        else:
            return None
    return steps


def _run_layers(steps: list[tuple[str, Any]], x: np.ndarray) -> np.ndarray:
    for kind, p in steps:
        if kind == "linear":
            x = x @ p[0] + p[1]
        elif kind == "tanh":
            x = np.tanh(x)
        else:
            x = np.maximum(x, 0.0)
    return x


def numpy_actor(model: Any) -> NumpyActor | None:
    """The deterministic action of an SB3 PPO or SAC MlpPolicy, evaluated in numpy (batch in, batch out).

    The same arithmetic as ``model.predict(obs, deterministic=True)`` (PPO: the mean clipped to the
    action space; SAC: tanh of the mean, scaled to the space) without torch's per-call overhead, which
    dominates a fleet print that asks the policy once per step. None when the policy is not a plain
    MLP on flat observations (then ``predict`` is used)."""
    from stable_baselines3.common.torch_layers import FlattenExtractor

    pol = model.policy
    space = model.action_space
    low, high = space.low.astype(np.float64), space.high.astype(np.float64)
    if hasattr(pol, "actor"):  # SAC
        actor = pol.actor
        if getattr(actor, "use_sde", False) or not isinstance(actor.features_extractor, FlattenExtractor):
            return None
        body, head = _numpy_layers(actor.latent_pi), _numpy_layers([actor.mu])
        if body is None or head is None:
            return None
        return lambda x: low + (np.tanh(_run_layers(head, _run_layers(body, x))) + 1.0) * 0.5 * (high - low)
    if getattr(pol, "use_sde", False) or not isinstance(pol.pi_features_extractor, FlattenExtractor):
        return None
    body, head = _numpy_layers(pol.mlp_extractor.policy_net), _numpy_layers([pol.action_net])
    if body is None or head is None:
        return None
    return lambda x: np.clip(_run_layers(head, _run_layers(body, x)), low, high)


@dataclass
class ResidualPolicy:
    """A loaded policy: ``policy(obs)`` -> deterministic action for one observation or a batch."""

    model: Any
    obs_rms: Any | None
    clip_obs: float
    epsilon: float
    path: Path
    actor: NumpyActor | None = None  # numpy inference (see :func:`numpy_actor`); None: model.predict

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self.obs_rms is None:
            return obs
        return np.clip((obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon),
                       -self.clip_obs, self.clip_obs).astype(np.float32)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        if self.actor is not None:
            x = self.normalize(obs).astype(np.float64)
            return self.actor(x[None] if x.ndim == 1 else x)[0 if x.ndim == 1 else slice(None)].astype(np.float32)
        action, _ = self.model.predict(self.normalize(obs), deterministic=True)
        return np.asarray(action, dtype=np.float32)

    @property
    def observation_space(self) -> Any:
        return self.model.observation_space

    @property
    def action_space(self) -> Any:
        return self.model.action_space


def _trained_normalised(zip_path: Path) -> bool:
    """Whether the policy's saved settings say it trained on normalised observations (False if unknown)."""
    return bool(_saved_settings(zip_path, lenient=True).get(NORMALISED_KEY, False))


def load_policy(path: str | Path, algo: str | None = None, device: str = "cpu") -> ResidualPolicy:
    """Load a saved policy (and its stats, if present) for evaluation."""
    zip_path = resolve_policy_path(path)
    cls = _algo_class(algo or _detect_algo(zip_path))
    model = cls.load(zip_path, device=device)
    obs_rms, clip_obs, eps = None, 10.0, 1e-8
    stats = stats_path(zip_path)
    if not stats.is_file():
        if _trained_normalised(zip_path):
            raise FileNotFoundError(f"policy {zip_path} was trained on normalised observations, but its statistics"
                                    f" {stats} are missing: without them it would see raw observations")
    else:
        with stats.open("rb") as fh:
            vecnorm = pickle.load(fh)
        if getattr(vecnorm, "norm_obs", False):
            obs_rms, clip_obs, eps = vecnorm.obs_rms, float(vecnorm.clip_obs), float(vecnorm.epsilon)
    return ResidualPolicy(model=model, obs_rms=obs_rms, clip_obs=clip_obs, epsilon=eps, path=zip_path,
                          actor=numpy_actor(model))
