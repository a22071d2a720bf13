"""The compared controllers: plain SE(3), SE(3) with integral action, and SE(3) plus a learned residual.

All three run the same residual-mode environment: the classical ones send a zero residual (which
reproduces the SE(3) controller exactly), the learned one sends its policy's action. The integral
controller differs only by ``flight.ki`` in the environment's config.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

Actor = Callable[[np.ndarray], np.ndarray]

DEFAULT_KI = 4.0  # integral gain of the classical rival, 1/s^3 per kg (see baselines/configs/eval.yaml)


@dataclass(frozen=True)
class ControllerSpec:
    """A controller to evaluate: its table name, integral gain, and policy file (None: classical)."""

    name: str
    ki: float = 0.0
    policy: str | None = None

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("a controller needs a name, got ''")
        if not np.isfinite(self.ki) or self.ki < 0:
            raise ValueError(f"controller {self.name!r}: ki must be finite and >= 0, got {self.ki!r}")

    @property
    def learned(self) -> bool:
        return self.policy is not None


def classical_controllers(ki: float = DEFAULT_KI) -> list[ControllerSpec]:
    """Plain SE(3) (``se3``) and SE(3) with integral action on the position error (``se3_integral``)."""
    return [ControllerSpec("se3", 0.0), ControllerSpec("se3_integral", float(ki))]


def zero_actor(action_space: Any) -> Actor:
    """The classical controller in residual mode: always the zero residual."""
    zero = np.zeros(action_space.shape, dtype=action_space.dtype)
    return lambda obs: zero


def make_actor(spec: ControllerSpec, action_space: Any) -> Actor:
    """The action function of a controller for an env with ``action_space``."""
    if spec.policy is None:
        return zero_actor(action_space)
    from ..training.policy import load_policy

    policy = load_policy(spec.policy)
    if tuple(policy.action_space.shape) != tuple(action_space.shape):
        raise ValueError(
            f"policy {spec.policy!r} acts in shape {policy.action_space.shape}, the env expects {action_space.shape}"
        )
    return policy
