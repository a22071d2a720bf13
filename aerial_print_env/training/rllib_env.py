"""The fleet ParallelEnv as an RLlib MultiAgentEnv (needs ``ray[rllib]``; import it only when training with RLlib).

RLlib's own ``ParallelPettingZooEnv`` wrapper almost fits. Our agents leave ``env.agents`` at different
times (a UAV that finished its chunks or failed terminates, the others fly on), and the wrapper
handles that: each step returns data only for the agents still live before it, RLlib's env runner
then asks the policy for actions of exactly the agents that got an observation and are not done,
which is what residual mode needs (an action for every live agent, no more). One case it gets
wrong: when the last agents leave on the same step, some terminated and others truncated, neither
``"__all__"`` is true, RLlib's vector env does not reset, and the next ``step({})`` hits a finished
episode. :class:`FleetMultiAgentEnv` sets ``"__all__"`` from ``env.agents`` being empty instead, keeps
``self.agents`` current (the wrapper sets it once: the live agents, and for one step those that
left in it, whose last observation that step returns) and ``possible_agents`` in the env's order.
"""

from __future__ import annotations

from typing import Any

from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

from ..evaluation.scenarios import env_kwargs as scenario_kwargs

#: the key, in the infos of an episode's last step, of the env's summary of the whole episode (its
#: return over every agent and step, and how many UAVs failed and finished): RLlib cuts a long episode
#: into pieces and hands its callbacks only the last one
EPISODE_KEY = "fleet_episode"


#: an episode's summary before its first step: its return, UAVs failed and finished
_NO_SUMMARY = {"return": 0.0, "failed": 0, "finished": 0}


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
        config = config if config is not None else {}
        if env is None:
            from ..envs import parallel_env

            env = parallel_env(**fleet_env_kwargs(config))  # it reads overrides, small_world and scenario
        super().__init__(env)
        self.possible_agents = list(self.par_env.possible_agents)  # the wrapper's come from a set: unordered
        self.agents = list(self.par_env.agents)
        # episode seeds of its own: the run's seed, this env's runner and place in it (RLlib's EnvContext),
        # and the episode's number, so that no two envs of a run replay one episode and every episode is seeded
        seed = config.get("seed")  # a dict, or RLlib's EnvContext (a dict with the runner's indices)
        self._stream = None if seed is None else (int(seed), int(getattr(config, "worker_index", 0)),
                                                  int(getattr(config, "vector_index", 0)))
        self._episodes = 0
        self._summary = dict(_NO_SUMMARY)

    def _episode_seed(self, seed: int | None) -> int | None:
        """This episode's seed: from the env's own stream when the run gave one, else RLlib's."""
        if self._stream is None:
            return seed
        import numpy as np

        self._episodes += 1
        return int(np.random.SeedSequence([*self._stream, self._episodes]).generate_state(1)[0])

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        obs, infos = super().reset(seed=self._episode_seed(seed), options=options)
        self.agents = list(self.par_env.agents)
        self._summary = dict(_NO_SUMMARY)
        return obs, infos

    def step(self, action_dict: dict) -> tuple[dict, dict, dict, dict, dict]:
        gone = set(self.agents) - set(self.par_env.agents)  # left last step: no action of theirs applies
        obs, rewards, terms, truncs, infos = self.par_env.step({a: v for a, v in action_dict.items() if a not in gone})
        live = set(self.par_env.agents)
        # the live agents and, for this step, those that left in it (their last observation is in ``obs``,
        # and RLlib's env check wants every agent of a step's observations among the env's agents)
        self.agents = [] if not live else [a for a in self.possible_agents if a in live or a in obs]
        summary = self._summary
        summary["return"] += float(sum(rewards.values()))
        for agent in terms:
            if terms[agent] or truncs[agent]:  # the agent leaves: how, from its last info
                info = infos.get(agent) or {}
                summary["failed"] += bool(info.get("failure"))
                summary["finished"] += bool(info.get("finished"))
        over = not live
        if over:
            for agent in infos:
                infos[agent] = {**infos[agent], EPISODE_KEY: dict(summary)}
        terms["__all__"] = over and all(terms.values())
        truncs["__all__"] = over and not terms["__all__"]
        return obs, rewards, terms, truncs, infos
