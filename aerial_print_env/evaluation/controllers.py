"""The compared controllers: plain SE(3), SE(3) with integral action, SE(3) with a nozzle
disturbance observer, the same with the measured external force fed forward, and SE(3) plus a
learned residual.

All run the same residual-mode environment: ``se3`` and ``se3_integral`` send a zero residual
(which reproduces the SE(3) controller exactly; the integral controller differs only by
``flight.ki``), ``se3_dob`` offsets the position setpoint by minus the environment's own
filtered, commanded-referenced nozzle error (a disturbance observer on the nozzle: the integral
term acts on the body, so it cannot remove the offset the wind's tilt puts at the end of the
arm), ``se3_fob`` adds to ``se3_dob`` the residual acceleration minus the observation's
``disturbance`` (the mean external force per kg of the last policy step: an accelerometer's, see
:mod:`aerial_print_env.sim.force_sensor`), ``se3_fob_tick`` feeds the force forward from the last
controller tick instead, refreshed every tick inside the env (``env.residual_base:
force_observer_tick``, with a zero action), and a learned controller sends its policy's action.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

Actor = Callable[[np.ndarray], np.ndarray]

DEFAULT_KI = 4.0  # integral gain of the classical rival, 1/s^3 per kg (see baselines/configs/eval.yaml)


@dataclass(frozen=True)
class ControllerSpec:
    """A controller to evaluate: its table name, integral gain, and policy file (None: classical)."""

    name: str
    ki: float = 0.0
    policy: str | None = None
    observer: bool = False  # the nozzle disturbance observer (se3_dob)
    feed_forward: bool = False  # with the observer, the measured external force fed forward (se3_fob)
    per_tick: bool = False  # the feed-forward refreshed every controller tick inside the env (se3_fob_tick)

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("a controller needs a name, got ''")
        if not np.isfinite(self.ki) or self.ki < 0:
            raise ValueError(f"controller {self.name!r}: ki must be finite and >= 0, got {self.ki!r}")
        if self.observer and self.policy is not None:
            raise ValueError(f"controller {self.name!r}: a disturbance observer and a policy cannot be combined")
        if self.feed_forward and not self.observer:
            raise ValueError(f"controller {self.name!r}: the force feed-forward needs the observer (observer=True)")
        if self.per_tick and not self.feed_forward:
            raise ValueError(f"controller {self.name!r}: a per-tick feed-forward needs feed_forward=True")

    @property
    def learned(self) -> bool:
        return self.policy is not None


#: the env settings the disturbance observer needs: the filtered nozzle error, measured from where
#: the residual sent the nozzle (observation only: they never change a rollout)
OBSERVER_ENV = {"error_filter_s": 1.0, "error_filter_reference": "commanded"}
#: what the force feed-forward (se3_fob) sees besides: the last step's mean external force per kg, and the
#: filtered error measured from where the setpoint offset alone sent the nozzle (its acceleration
#: residual cancels a force, it does not move the equilibrium by a / kx)
FEED_FORWARD_ENV = {"observe_disturbance": True, "error_filter_reference": "setpoint"}
#: and se3_fob_tick's base inside the env: the observer's offset and the force of each tick fed forward
#: at the next (a zero action flies it)
PER_TICK_ENV = {"residual_base": "force_observer_tick"}

#: the classical controller (its evaluation name) a zero residual flies, by ``env.residual_base``
BASE_CONTROLLERS = {"none": "se3", "observer": "se3_dob", "force_observer": "se3_fob",
                    "force_observer_tick": "se3_fob_tick"}


def base_controller(env_kwargs: Mapping[str, Any]) -> str:
    """The evaluation name of the law a zero residual flies in a training config's ``env_kwargs``."""
    env = ((env_kwargs or {}).get("overrides") or {}).get("env") or {}
    return BASE_CONTROLLERS.get(str(env.get("residual_base", "none")), "se3")


def with_observer_filter(env: Mapping[str, Any], base: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """``env`` settings plus what the nozzle disturbance observer must see: the filtered,
    commanded-referenced nozzle error, unless ``env`` (or the ``base`` settings it goes over)
    already observes a filtered error."""
    out = dict(env)
    if not ({**(base or {}), **out}.get("error_filter_s") or 0) > 0:
        out.update(OBSERVER_ENV)
    out.setdefault("error_filter_reference", OBSERVER_ENV["error_filter_reference"])
    return out


def classical_controllers(ki: float = DEFAULT_KI, observer: bool = True) -> list[ControllerSpec]:
    """Plain SE(3) (``se3``), SE(3) with integral action on the position error (``se3_integral``)
    and, unless ``observer`` is False, SE(3) with the nozzle disturbance observer (``se3_dob``) and
    that with the measured external force fed forward, from the last policy step's mean
    (``se3_fob``) and from the last controller tick (``se3_fob_tick``)."""
    specs = [ControllerSpec("se3", 0.0), ControllerSpec("se3_integral", float(ki))]
    return specs + ([ControllerSpec("se3_dob", observer=True),
                     ControllerSpec("se3_fob", observer=True, feed_forward=True),
                     ControllerSpec("se3_fob_tick", observer=True, feed_forward=True, per_tick=True)]
                    if observer else [])


def observer_actor(action_space: Any, env_cfg: Any, feed_forward: bool = False) -> Actor:
    """The nozzle disturbance observer: the setpoint offset by minus the observation's filtered
    nozzle error turned into the world frame, ``a[3:6] = clip(-R f / residual_position)``; with
    ``feed_forward`` also the residual acceleration minus the observed external force per kg,
    ``a[0:3] = clip(-R d / residual_acceleration)`` (``se3_fob``)."""
    from ..envs.observation import observation_structure

    layout = observation_structure(env_cfg)
    if feed_forward and "disturbance" not in layout:
        raise ValueError("se3_fob needs the env's disturbance field (env.observe_disturbance: true), got"
                         f" observe_disturbance={env_cfg.observe_disturbance!r}")
    if "filtered_error" not in layout or env_cfg.error_filter_reference not in ("commanded", "setpoint"):
        raise ValueError("se3_dob needs the env's filtered, commanded-referenced nozzle error"
                         f" (env.error_filter_s > 0 and env.error_filter_reference='commanded'), got"
                         f" error_filter_s={env_cfg.error_filter_s!r},"
                         f" error_filter_reference={env_cfg.error_filter_reference!r}")
    rot, err = layout["rotation"], layout["filtered_error"]
    force = layout.get("disturbance") if feed_forward else None
    scale, acc_scale = float(env_cfg.residual_position), float(env_cfg.residual_acceleration)
    dtype = action_space.dtype

    def act(obs: np.ndarray) -> np.ndarray:
        a = np.zeros(action_space.shape, dtype=dtype)
        r = np.asarray(obs[rot], dtype=np.float64).reshape(3, 3)
        a[3:6] = np.clip(-(r @ np.asarray(obs[err], dtype=np.float64)) / scale, -1.0, 1.0)
        if force is not None:
            a[0:3] = np.clip(-(r @ np.asarray(obs[force], dtype=np.float64)) / acc_scale, -1.0, 1.0)
        return a

    return act


def zero_actor(action_space: Any) -> Actor:
    """The classical controller in residual mode: always the zero residual."""
    zero = np.zeros(action_space.shape, dtype=action_space.dtype)
    return lambda obs: zero


def make_actor(spec: ControllerSpec, action_space: Any, env_cfg: Any = None, observation_space: Any = None) -> Actor:
    """The action function of a controller for an env with ``action_space`` (and ``env_cfg``, its
    ``EnvConfig``, which the observer reads its observation layout from)."""
    if spec.per_tick:  # the env's own base flies it (PER_TICK_ENV): the zero residual
        if env_cfg is not None and env_cfg.residual_base != PER_TICK_ENV["residual_base"]:
            raise ValueError(f"{spec.name} is the env's own base: it needs env.residual_base ="
                             f" {PER_TICK_ENV['residual_base']!r}, got {env_cfg.residual_base!r}")
        return zero_actor(action_space)
    if spec.observer:
        if env_cfg is None:
            raise ValueError(f"controller {spec.name!r} needs the env's EnvConfig")
        return observer_actor(action_space, env_cfg, feed_forward=spec.feed_forward)
    if spec.policy is None:
        return zero_actor(action_space)
    from .policy import load_policy

    policy = load_policy(spec.policy)
    if tuple(policy.action_space.shape) != tuple(action_space.shape):
        raise ValueError(
            f"policy {spec.policy!r} acts in shape {policy.action_space.shape}, the env expects {action_space.shape}"
        )
    if observation_space is not None and tuple(policy.observation_space.shape) != tuple(observation_space.shape):
        from .policy import scales_path

        raise ValueError(
            f"policy {spec.policy!r} observes shape {policy.observation_space.shape}, the env gives"
            f" {observation_space.shape}: its env settings ({scales_path(policy.path)}) are missing or differ"
        )
    return policy
