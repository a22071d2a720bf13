"""The PettingZoo ParallelEnv of the fleet: one agent per UAV, printing a whole task graph together.

``aerial_print_env.parallel_env(**kwargs)`` makes an :class:`AerialPrintParallelEnv`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from ..config import Config
from ..sim.failures import Failure
from ..sim.mission import Mission, Phase
from ..sim.track_store import track_rows
from ..sim.world import FleetSim
from . import common
from .assets import WorldAssets, build_assets, load_plan_dir
from .common import ACTION_ACC, ACTION_DIM, ACTION_POS, check_action
from .fleet_view import FleetView, fleet_view
from .action_shaping import ActionShaping
from .observation import ObservationMemory, memory_dim, obs_dim, observations
from .presets import apply_preset
from .reward import RewardTracker, episode_metrics

_EXTRA = ("plan", "toolpaths", "graph", "render_mode")
PHASE_NAMES = [p.name.lower() for p in Phase]
FAILURE_NAMES = ["" if f == Failure.NONE else f.reason for f in Failure]
_FINISHED, _PRINT = int(Phase.FINISHED), int(Phase.PRINT)


class AerialPrintParallelEnv(ParallelEnv):
    """A fleet of printing UAVs in one MuJoCo world, one PettingZoo agent per UAV (``uav_0`` ...).

    With no arguments it is the paper's case: the built-in dome, its plan and schedule, 8 UAVs
    of 4 L. ``preset="concurrent"`` prints the ring instead, four UAVs at once (see
    :mod:`aerial_print_env.envs.presets`; ``"paper"``: the dome). Keywords: ``preset`` or ``config``
    (YAML path, mapping or Config), ``overrides`` (nested mapping),
    any config section (``fleet={...}``, ``scenario="disturbed"``), any ``env`` setting by name
    (``control_mode="residual"``), ``plan`` (a ChunkPlan or a plan folder), ``toolpaths``
    (chunk id -> Toolpath), ``graph`` (a TaskGraph), ``render_mode`` (``"rgb_array"`` or
    ``"human"``); an unknown keyword raises ConfigError. Planning, slicing and reference
    generation run once and are cached (:mod:`aerial_print_env.envs.assets`). The optional memory
    fields of the observation are cleared for every UAV that did not print during a step, so each
    print starts from a clear memory, as an episode of the single-UAV environment does.

    **Control modes.** ``classical``: the SE(3) controller flies every UAV and actions are ignored
    (pass ``{}``); the environment is the baseline. ``residual``: each agent's action (Box
    [-1, 1]^6) corrects its UAV's controller: ``a[0:3] * env.residual_acceleration`` is added to
    the desired acceleration, ``a[3:6] * env.residual_position`` to the position setpoint (world
    frame, m/s^2 and m); a zero action reproduces the classical rollout exactly. Every live agent
    must act; NaN raises, out-of-range raises or is clipped (``env.action_out_of_bounds``).

    **Rates.** One ``step`` is ``dt = 1 / env.policy_rate_hz`` s (50 Hz); the controller runs at
    ``flight.controller_rate_hz`` (100 Hz) and the physics at ``flight.physics_rate_hz`` (500 Hz).

    **Observation** (Box, float32, ``28 + 3 L`` values; L = ``env.lookahead_points``, 5): see
    :mod:`aerial_print_env.envs.observation` for the table: nozzle and body position errors, velocity
    and velocity error in the body frame, the attitude matrix, body rates, arm angle and rate,
    the next L reference nozzle points relative to the nozzle, the extrusion flag, the material
    left.

    **Fleet view.** Every agent's info holds ``info["fleet"]``, the same
    :class:`~aerial_print_env.envs.fleet_view.FleetView` of the whole fleet: the agents whose UAVs
    fly, print, hold (wait airborne for their chunk), sit docked with work left, are done, failed.

    **Global state** (``state()``, for centralised critics): MuJoCo's qpos and qvel, every tank's
    contents (m^3) and the time (s), float32; ``state_space`` is its Box.

    **Reward** of agent i per step: deposition (the material laid, scored by its deviation from
    the G-code move it was meant to be), tracking (the nozzle against its reference while that
    extrudes), progress (planned path newly covered correctly), failure; each term also in
    ``info["reward_<term>"]`` (formula in :mod:`aerial_print_env.envs.reward`).

    **Termination and truncation.** An agent terminates when its UAV fails (``info["failure"]``:
    hit_ground, hit_uav, hit_part, flip, left_site) or when it has printed its chunks and is back
    on its pad (``"finished"``); the other agents go on. A non-finite state terminates everyone
    (``"nan_state"``). All agents are truncated at ``env.max_episode_s`` (when > 0) or at
    ``env.time_limit_factor`` times the schedule's makespan (lengthened by how much longer the
    flown print tracks and flights take than the schedule's) plus a minute. On the last step
    every agent's info holds ``metrics`` (the whole print: ``rms_mm``, ``shape_rms_mm``,
    ``p95_mm``, ``within_1mm``, ``within_2p5mm``, ``coverage``, ``extrusion_error``,
    ``unsupported``, ``material_used_l``, ``print_time_s``, ``crashes``, ...; see
    :class:`aerial_print_env.sim.metrics.PrintMetrics`) and ``chunk_metrics`` (the same per chunk).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "name": "aerial_print_v0", "is_parallelizable": True,
                "render_fps": 25}

    def __init__(self, **kwargs: Any) -> None:
        cfg, extra = common.resolve_config(apply_preset(kwargs), _EXTRA)
        self.render_mode = extra.get("render_mode")
        if self.render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None,"
                             f" got {self.render_mode!r}")
        self.assets = make_assets(cfg, extra)
        self.config = cfg
        self.sim = FleetSim(cfg, self.assets.graph, self.assets.tracks, {c.id: c.mesh for c in self.assets.plan.chunks})
        self.paths = self.assets.paths(cfg.slicer.bead_width)
        self.rewards_of = RewardTracker(self.sim, self.paths, cfg.env)
        n = self.sim.n
        self.possible_agents = [f"uav_{i}" for i in range(n)]
        self.agent_index = {a: i for i, a in enumerate(self.possible_agents)}
        d = obs_dim(cfg.env)
        self._obs_space = spaces.Box(-np.inf, np.inf, (d,), np.float32)
        self._act_space = spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32)
        m = self.sim.model
        self.state_space = spaces.Box(-np.inf, np.inf, (m.nq + m.nv + n + 1,), np.float32)
        self.observation_spaces = {a: self._obs_space for a in self.possible_agents}
        self.action_spaces = {a: self._act_space for a in self.possible_agents}
        self.dt = self.sim.step_dt
        env = cfg.env
        # the optional memory fields of the observation, kept over the whole episode for every UAV
        kx = self.sim.config.flight.kx
        self.memory = ObservationMemory(self.sim.n, env, self.dt, kx) if memory_dim(env) else None
        self.shaping = ActionShaping(self.sim.n, env, self.dt)  # the residuals' low-pass, the action-rate term
        self.time_limit = env.max_episode_s if env.max_episode_s > 0 else \
            env.time_limit_factor * planned_duration(self.assets, self.sim.dt, self.sim.mission) + 60.0
        self.agents: list[str] = []
        self._live: set[str] = set()
        self._rows_of: dict[tuple[str, ...], np.ndarray | slice] = {}  # agent names -> their UAV rows
        self._fleet_key, self._fleet_view = b"", None  # the fleet view and the phases and failures it shows
        self._viewer = None

    # -- spaces ----------------------------------------------------------------------------
    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    # -- episode ---------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        self.sim.reset(seed)
        self.rewards_of.reset()
        if self.memory is not None:
            self.memory.reset()
        self.shaping.reset()
        self.agents = [a for a in self.possible_agents]
        self._live = set(self.agents)
        obs = self._observe()
        return obs, dict(zip(self.agents, self._infos([self.agent_index[a] for a in self.agents])))

    def _rows(self, names: tuple[str, ...]) -> np.ndarray | slice:
        """The UAV rows of these agents, in their order (``slice(None)``: every agent, in order)."""
        idx = self._rows_of.get(names)
        if idx is None:
            idx = slice(None) if list(names) == self.possible_agents else \
                np.array([self.agent_index[a] for a in names], dtype=np.int64)
            self._rows_of[names] = idx
        return idx

    def _observe(self) -> dict:
        if not self.agents:
            return {}
        o = observations(self.sim, self.config.env, self._rows(tuple(self.agents)), self.memory)
        return dict(zip(self.agents, o))

    def _infos(self, uavs: list[int]) -> list[dict]:
        """The per-agent info of the given UAVs (arrays read once as lists: this runs every step)."""
        sim = self.sim
        phase, chunk, fail = sim.mission.phase.tolist(), sim.mission.chunk.tolist(), sim.failure.tolist()
        litres = (sim.material * 1e3).tolist()
        fleet = self.fleet()
        return [{"phase": PHASE_NAMES[phase[u]], "chunk": chunk[u], "failure": FAILURE_NAMES[fail[u]],
                 "time_s": sim.time, "material_left_l": litres[u], "fleet": fleet} for u in uavs]

    def fleet(self) -> FleetView:
        """Which agents' UAVs fly, print, hold, sit docked, are done or failed now (every agent's ``info["fleet"]``;
        built again only when a phase or a failure changed: a view is immutable)."""
        phase, failure = self.sim.mission.phase, self.sim.failure
        key = phase.tobytes() + failure.tobytes()
        if key != self._fleet_key or self._fleet_view is None:
            self._fleet_key, self._fleet_view = key, fleet_view(self.possible_agents, phase, failure)
        return self._fleet_view

    def _residuals(self, actions: dict) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray | None]:
        """The residual acceleration and position setpoint (N, 3) each, and the actions (N, 6) they
        come from (all None in classical mode)."""
        env = self.config.env
        if env.control_mode == "classical":
            return None, None, None
        if actions.keys() != self._live:
            unknown = sorted(set(actions) - self._live)
            if unknown:
                raise ValueError(f"actions given for agents that are not live: {unknown} (live: {self.agents})")
            raise ValueError(f"no action for live agents {sorted(self._live - set(actions))}")
        n = self.sim.n
        a = np.zeros((n, ACTION_DIM))
        names = tuple(actions)
        try:
            stacked = np.asarray([actions[k] for k in names], dtype=np.float64)
        except (ValueError, TypeError):
            stacked = None
        big = max(float(stacked.max()), -float(stacked.min())) \
            if stacked is not None and stacked.shape == (len(names), ACTION_DIM) and stacked.size \
            else math.nan  # the largest |value|; NaN also when an action holds a NaN (max() and min() pass it on)
        if big <= 1.0 or (math.isfinite(big) and env.action_out_of_bounds == "clip"):
            a[self._rows(names)] = stacked if big <= 1.0 else np.clip(stacked, -1.0, 1.0)
        else:  # something is wrong: find and name it
            for agent, act in actions.items():
                a[self.agent_index[agent]] = check_action(act, env, agent)
        return a[:, ACTION_ACC] * env.residual_acceleration, a[:, ACTION_POS] * env.residual_position, a

    def step(self, actions: dict) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset()")
        acc, pos, taken = self._residuals(actions or {})
        applied = taken
        if taken is not None and self.shaping.filters:  # the residuals the controllers receive
            env = self.config.env
            applied = self.shaping.apply(taken, None if self.memory is None else self.memory.error,
                                           None if self.memory is None else self.memory.force)
            acc = applied[:, ACTION_ACC] * env.residual_acceleration
            pos = applied[:, ACTION_POS] * env.residual_position
        printing = self.sim.mission.phase == _PRINT
        info = self.sim.step(acc, pos, self.shaping.tick_feed_forward if taken is not None else 0.0)
        if self.memory is not None:
            self.memory.update(self.sim, applied)
            self.memory.reset(~printing)  # each print starts from a clear memory, as a single-env episode
        failed = np.zeros(self.sim.n, bool)
        failed[info["failed"]] = True
        rate = self.shaping.rate_term(taken) if taken is not None else None
        starts = ~printing & (self.sim.mission.phase == _PRINT)
        if starts.any():  # a print starts from a clear residual filter and last action, as a single-env episode
            self.shaping.reset(starts)
        reward, mean_dev, reward_terms = self.rewards_of.step(info["beads"], failed, rate)
        term_keys = ["reward_" + k for k in reward_terms]
        term_rows = list(zip(*[v.tolist() for v in reward_terms.values()]))  # per UAV, the terms' values
        sim = self.sim
        nan = bool(sim.nan_reason)
        truncate = sim.time >= self.time_limit - 1e-9
        rewards, terms, truncs, infos = {}, {}, {}, {}
        index = self.agent_index
        phase, fail, hit = sim.mission.phase.tolist(), sim.failure.tolist(), failed.tolist()
        rew, dev = reward.tolist(), mean_dev.tolist()
        chunk, litres = sim.mission.chunk.tolist(), (sim.material * 1e3).tolist()
        fleet, time_s = self.fleet(), sim.time
        for a in self.agents:  # the per-agent dicts, built in one pass (this runs every step)
            u = index[a]
            rewards[a] = rew[u]
            finished = phase[u] == _FINISHED
            done = nan or hit[u] or finished or fail[u] != 0
            terms[a] = done
            truncs[a] = truncate and not done
            infos[a] = info = {"phase": PHASE_NAMES[phase[u]], "chunk": chunk[u], "failure": FAILURE_NAMES[fail[u]],
                               "time_s": time_s, "material_left_l": litres[u], "fleet": fleet}
            if nan:
                info["failure"] = "nan_state"
                info["nan_reason"] = sim.nan_reason
            elif finished:
                info["failure"] = ""
                info["finished"] = True
            info["deviation"] = dev[u] if math.isfinite(dev[u]) else 0.0
            info.update(zip(term_keys, term_rows[u]))
        live = [a for a in self.agents if not (terms[a] or truncs[a])]
        obs = self._observe()
        if not live:
            self.sim.finish()
            whole, per = episode_metrics(sim, self.paths)
            for a in infos:
                infos[a]["metrics"] = whole
                infos[a]["chunk_metrics"] = per
        self.agents = live
        self._live = set(live)
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terms, truncs, infos

    # -- rendering -------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        if self.render_mode == "rgb_array":
            env = self.config.env
            return self.sim.render(env.render_width, env.render_height)
        return self._render_human()

    def _render_human(self) -> None:
        """The live 3D view in the browser (:class:`~aerial_print_env.viewer.live.LiveView`, on
        ``env.viewer_port``; the address is printed once), brought up to date."""
        from ..viewer.live import LiveView

        if self._viewer is None:
            self._viewer = LiveView(self.sim, {c.id: c.mesh for c in self.assets.plan.chunks},
                                    port=self.config.env.viewer_port)
        self._viewer.update()
        return None

    def state(self) -> np.ndarray:
        """The global state: MuJoCo's qpos and qvel, the tank contents (m^3) and the time (s), in ``state_space``."""
        s = self.sim
        return np.concatenate([s.data.qpos, s.data.qvel, s.material, [s.time]]).astype(np.float32)

    def close(self) -> None:
        self.sim.close()
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None


def planned_duration(assets: WorldAssets, dt: float, mission: Mission | None = None) -> float:
    """The schedule's makespan, lengthened by however much longer the flown print tracks are
    than the print times the schedule assumed (corners and accelerations slow a print down) and,
    given the ``mission``, its flights than the schedule's (rest-to-rest legs up to the cruise
    altitude and down, out and back, against the schedule's straight transits: what matters for a
    small part)."""
    extra = sum(max(0.0, track_rows(assets.tracks, t.id) * dt - t.print_s) for t in assets.graph.tasks)
    if mission is not None:
        for s in assets.graph.schedule.slots:
            scheduled = (s.start_s - s.depart_s) + (s.return_s - s.end_s)
            extra += max(0.0, 2.0 * mission.transit_bound(s.chunk_id) - scheduled)
    return assets.graph.makespan_s + extra


def make_assets(cfg: Config, extra: dict) -> WorldAssets:
    """Assets from the ``plan``/``toolpaths``/``graph`` keywords, or from the config's mesh."""
    plan = extra.get("plan")
    toolpaths = extra.get("toolpaths")
    graph = extra.get("graph")
    if isinstance(plan, (str, Path)):
        plan, tp_dir, graph_dir = load_plan_dir(plan, cfg)
        toolpaths = toolpaths if toolpaths is not None else tp_dir
        graph = graph if graph is not None else graph_dir
    return build_assets(cfg, plan, toolpaths, graph)


def parallel_env(**kwargs: Any) -> AerialPrintParallelEnv:
    """The fleet environment (see :class:`AerialPrintParallelEnv`); ``preset="concurrent"`` for the
    print where four UAVs print at once."""
    return AerialPrintParallelEnv(**kwargs)
