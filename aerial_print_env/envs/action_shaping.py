"""What an agent's residual action becomes before the controller sees it, and what changing it costs.

A policy that chatters (its action swinging over much of its range from one policy step to the
next, held for the step) shakes the nozzle it means to steady. Two settings, both off by default
(the action is then applied as given and costs nothing, bit for bit as before):

* ``env.residual_filter_s`` (tau): the residual the controller receives is the action low-pass
  filtered, ``u_k = u_{k-1} + alpha (a_k - u_{k-1})`` with ``alpha = 1 - exp(-dt / tau)`` (dt: the
  policy step), ``u = 0`` at reset. The filter's state ``u`` is what the controller got, so it is
  what ``observe_previous_action`` shows and what the ``commanded`` error filter subtracts.
* ``env.reward_action_rate`` (w): the reward term ``action_rate = -w * mean_j (a_k,j - a_{k-1},j)^2``
  on the policy's own action (a_{-1} = 0 at reset), in ``info["reward_action_rate"]``.

One object holds both for N UAVs (the single env's one, a fleet's, or the batched vector env's
lanes, whose sub-envs view its rows as they view its observation memory).
"""

from __future__ import annotations

import math

import numpy as np

from ..config.env import EnvConfig
from .common import ACTION_DIM


class ActionShaping:
    """The residual low-pass and the action-rate term of N agents (module docstring)."""

    def __init__(self, n: int, cfg: EnvConfig, dt: float) -> None:
        tau = cfg.residual_filter_s
        self.alpha = 1.0 - math.exp(-dt / tau) if tau > 0 else 1.0
        self.weight = cfg.reward_action_rate
        self.applied = np.zeros((n, ACTION_DIM))  # the filter's state: the residual last applied
        self.last = np.zeros((n, ACTION_DIM))  # the policy's last action (for the rate term)

    @property
    def filters(self) -> bool:
        """Whether the residual is filtered (otherwise :meth:`apply` returns the action itself)."""
        return self.alpha < 1.0

    @property
    def rates(self) -> bool:
        """Whether the action-rate term is on."""
        return self.weight > 0.0

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Forget the past of every agent (or of those where ``mask`` holds): no residual, no last action."""
        sel = slice(None) if mask is None else np.asarray(mask, bool)
        self.applied[sel] = 0.0
        self.last[sel] = 0.0

    def apply(self, action: np.ndarray) -> np.ndarray:
        """The residual (N, 6) the controller receives for the policy's ``action`` (N, 6); the action
        itself when the filter is off."""
        if not self.filters:
            return action
        self.applied += self.alpha * (action - self.applied)
        return self.applied.copy()

    def rate_term(self, action: np.ndarray) -> np.ndarray | None:
        """The step's ``action_rate`` reward term (N,) for the policy's ``action`` (N, 6), which
        becomes the last action; None when the term is off."""
        if not self.rates:
            return None
        d = action - self.last
        self.last[:] = action
        return -self.weight * np.mean(d * d, axis=1)
