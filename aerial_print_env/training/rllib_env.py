"""The fleet ParallelEnv as an RLlib MultiAgentEnv (needs ``ray[rllib]``; import it only when training with RLlib).

RLlib's own ``ParallelPettingZooEnv`` wrapper almost fits. Our agents leave ``env.agents`` at different
times (a UAV that finished its chunks or failed terminates, the others fly on), and the wrapper
handles that: each step returns data only for the agents still live before it, RLlib's env runner
then asks the policy for actions of exactly the agents that got an observation and are not done,
which is what residual mode needs (an action for every live agent, no more). One case it gets
wrong: when the last agents leave on the same step, some terminated and others truncated, neither
``"__all__"`` is true, RLlib's vector env does not reset, and the next ``step({})`` hits a finished
episode. :class:`FleetMultiAgentEnv` sets ``"__all__"`` from ``env.agents`` being empty instead, keeps
``self.agents`` current (the wrapper sets it once) and ``possible_agents`` in the env's order.
"""

from __future__ import annotations

from typing import Any

from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

from ..evaluation.scenarios import env_kwargs as scenario_kwargs


def fleet_env_kwargs(env_config: dict[str, Any]) -> dict[str, Any]:
    """``parallel_env`` keywords from an RLlib ``env_config``: residual mode, its ``overrides``
    (nested config sections), the ``scenario`` (a name of ``configs/`` or a YAML path; None: the
    config's own) and ``small_world`` (the two-UAV slab of :mod:`aerial_print_env.envs.small_world`).

    The env_config stays plain data (names and numbers), so it travels to remote env runners.
    """
    from ..config.schema import merge

    overrides = merge({"env": {"control_mode": "residual"}}, dict(env_config.get("overrides") or {}))
    if env_config.get("small_world"):
        from ..envs.small_world import small_world_kwargs

        kwargs = small_world_kwargs(**overrides)
    else:
        kwargs = {"overrides": overrides}
    scenario = env_config.get("scenario")
    return scenario_kwargs(scenario, extra=kwargs) if scenario else kwargs


class FleetMultiAgentEnv(ParallelPettingZooEnv):
    """``aerial_print_env.parallel_env`` in residual mode, one RLlib agent per UAV (``uav_0`` ...).

    Built from an RLlib ``env_config`` (see :func:`fleet_env_kwargs`); RLlib constructs it in every
    env runner, local or remote. ``env`` wraps a ParallelEnv made elsewhere instead (tests).
    """

    def __init__(self, config: dict[str, Any] | None = None, env: Any = None) -> None:
        if env is None:
            from ..envs import parallel_env

            env = parallel_env(**fleet_env_kwargs(dict(config or {})))
        super().__init__(env)
        self.possible_agents = list(self.par_env.possible_agents)  # the wrapper's come from a set: unordered
        self.agents = list(self.par_env.agents)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        obs, infos = super().reset(seed=seed, options=options)
        self.agents = list(self.par_env.agents)
        return obs, infos

    def step(self, action_dict: dict) -> tuple[dict, dict, dict, dict, dict]:
        obs, rewards, terms, truncs, infos = self.par_env.step(action_dict)
        self.agents = list(self.par_env.agents)
        over = not self.agents
        terms["__all__"] = over and all(terms.values())
        truncs["__all__"] = over and not terms["__all__"]
        return obs, rewards, terms, truncs, infos
