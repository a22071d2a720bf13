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

* ``env.residual_base = "observer"``: a zero action flies ``se3_dob`` rather than plain SE(3): the
  nozzle disturbance observer's setpoint offset, ``clip(-f / residual_position, -1, 1)`` on the
  position residual (f: the filtered, commanded-referenced nozzle error of the observation memory,
  world frame), is added to the (filtered) action and the sum clipped to [-1, 1]; the policy learns
  a correction of the best classical controller instead of a replacement for it. ``se3_dob`` reads
  the same f through the float32 observation, so the two agree to float32 rounding.
* ``env.residual_base = "force_observer"``: as ``observer``, and the acceleration residual also
  gets ``clip(-d / residual_acceleration, -1, 1)`` (d: the observed external force per kg, world
  frame, ``sim.force_sensor``): a zero action flies ``se3_fob``.
* ``env.residual_base = "force_observer_tick"``: as ``observer`` here, and the simulator feeds the
  force sensor's reading of each controller tick forward at the next one, ``clip(u_acc -
  d_tick / residual_acceleration, -1, 1)`` per tick (:attr:`ActionShaping.tick_feed_forward`, passed
  to ``FleetSim.step``): a zero action flies ``se3_fob_tick``, whose force is at most a tick old
  rather than a policy step's mean.

One object holds all of these for N UAVs (the single env's one, a fleet's, or the batched vector env's
lanes, whose sub-envs view its rows as they view its observation memory).
"""

from __future__ import annotations

import math

import numpy as np

from ..config.env import EnvConfig
from .common import ACTION_ACC, ACTION_DIM, ACTION_POS


class ActionShaping:
    """The residual low-pass and the action-rate term of N agents (module docstring)."""

    def __init__(self, n: int, cfg: EnvConfig, dt: float) -> None:
        tau = cfg.residual_filter_s
        self.alpha = 1.0 - math.exp(-dt / tau) if tau > 0 else 1.0
        self.weight = cfg.reward_action_rate
        self.observer = cfg.residual_base in ("observer", "force_observer", "force_observer_tick")
        self.feed_forward = cfg.residual_base == "force_observer"
        #: the per-tick force feed-forward's bound for the simulator's step, m/s^2 (0: none)
        self.tick_feed_forward = float(cfg.residual_acceleration) if cfg.residual_base == "force_observer_tick" else 0.0
        self.position_scale, self.acceleration_scale = cfg.residual_position, cfg.residual_acceleration
        self.applied = np.zeros((n, ACTION_DIM))  # the filter's state: the residual last applied
        self.last = np.zeros((n, ACTION_DIM))  # the policy's last action (for the rate term)

    @property
    def filters(self) -> bool:
        """Whether the residual differs from the action (filtered, or on the observer's offset;
        otherwise :meth:`apply` returns the action itself)."""
        return self.alpha < 1.0 or self.observer

    @property
    def rates(self) -> bool:
        """Whether the action-rate term is on."""
        return self.weight > 0.0

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Forget the past of every agent (or of those where ``mask`` holds): no residual, no last action."""
        sel = slice(None) if mask is None else np.asarray(mask, bool)
        self.applied[sel] = 0.0
        self.last[sel] = 0.0

    def apply(self, action: np.ndarray, error: np.ndarray | None = None, force: np.ndarray | None = None
              ) -> np.ndarray:
        """The residual (N, 6) the controller receives for the policy's ``action`` (N, 6) (with the
        observer base, ``error`` (N, 3) is the filtered nozzle error, world frame; with the force
        observer's, ``force`` (N, 3) the observed external force per kg, world frame); the action
        itself when nothing shapes it."""
        if not self.filters:
            return action
        if self.alpha < 1.0:
            self.applied += self.alpha * (action - self.applied)
        else:
            self.applied[:] = action
        if not self.observer:
            return self.applied.copy()
        u = self.applied.copy()
        u[:, ACTION_POS] += np.clip(-error / self.position_scale, -1.0, 1.0)
        if self.feed_forward:
            u[:, ACTION_ACC] += np.clip(-force / self.acceleration_scale, -1.0, 1.0)
        return np.clip(u, -1.0, 1.0, out=u)

    def rate_term(self, action: np.ndarray) -> np.ndarray | None:
        """The step's ``action_rate`` reward term (N,) for the policy's ``action`` (N, 6), which
        becomes the last action; None when the term is off."""
        if not self.rates:
            return None
        d = action - self.last
        self.last[:] = action
        return -self.weight * np.mean(d * d, axis=1)
