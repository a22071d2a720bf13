"""``AerialPrint-v0``: the single-agent view, one UAV printing one chunk in residual mode.

Each episode picks a chunk of the plan (``env.chunk``, or one drawn from the reset's seed when
it is -1) and starts its UAV already printing it: at the start of the chunk's print track
(``env.start="beginning"``: at rest above the first point), at the first move of a random layer
(``"layer"``) or of a random extrusion segment (``"segment"``). The UAV is put exactly on its
reference state there, and the part below that point (the chunks the chunk rests on and the
chunk's own earlier moves) is laid as printed beforehand, so the arm can collide with it. The
simulated world holds that UAV alone: in the fleet print the separation rule keeps the other
UAVs away from it. ``env.max_episode_s`` caps an episode (truncation); it terminates when the
chunk's print track ends or the UAV fails.

Observation, action (Box [-1, 1]^6, residual on the SE(3) controller) and reward are those of
one agent of the ParallelEnv (:mod:`aerial_print_env.envs.observation`), plus, when enabled, the
memory fields (``env.error_filter_s``: the filtered nozzle error; ``env.observe_previous_action``). ``control_mode`` is
``residual`` unless set; with ``classical`` the action is ignored. ``info`` holds the phase, the
chunk, the failure reason, and on the last step ``metrics``: the episode's beads against the
stretch of G-code its reference covered.

With ``env.structures`` (built-ins, mesh files or families such as ``family:dome``) each reset
first draws a structure from its seed, then a chunk and a start as above; the structure's plan,
G-code, schedule and print track come from a pool built by the full pipeline and cached by content
hash (:mod:`aerial_print_env.envs.structures`), and ``info["structure"]`` names it (entry, family,
parameters, key). The same seed gives the same structure, chunk and start.

With ``env.scenarios`` (named scenarios such as ``nominal``, ``noisy``, ``disturbed``, ``windy``,
or scenario YAML files) each reset also draws the episode's world: one of them, uniformly, laid
over the config (its settings replace the config's; those it does not name stay, so a
``wind.random_heading`` or ``mean_scale`` set for training applies to every windy draw).
``info["scenario"]`` names it. Each scenario flies its own simulator (arm mode, motor lag, wind,
gusts, noise); they share the plan's tracks, so a mix that changes whether the arm follows the
tool axis (``actuated``) is refused.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..config import Config, ConfigError
from ..config.schema import from_mapping, merge, read_yaml, to_mapping
from ..planning.taskgraph import Schedule, Slot, TaskGraph
from ..sim.failures import Failure
from ..sim.metrics import PathDistance, PrintMetrics, print_metrics, within_key
from ..sim.mission import Phase
from ..sim.references import PATH_S, SEGMENT
from ..sim.world import FleetSim
from . import common
from .common import ACTION_ACC, ACTION_DIM, ACTION_POS, check_action, is_integer
from .observation import ObservationMemory, obs_dim, observations
from .assets import WorldAssets, pipeline_settings
from .action_shaping import ActionShaping
from .reward import RewardTracker
from .sim_shelf import SimShelf
from .structures import Structure, StructurePool, check_structures, draw_structure
from .parallel import make_assets

#: the env's keywords that are not config settings (resolve_config sets them aside)
ENV_KEYWORDS = ("plan", "toolpaths", "graph", "render_mode", "assets", "shelf")
METRIC_KEYS_OF_PRINT = tuple(k for k in PrintMetrics.__dataclass_fields__ if k not in ("beads", "within"))


def scenario_configs(cfg: Config) -> dict[str, Config]:
    """The config of each scenario of ``env.scenarios``: the named scenario's section laid over the
    config (empty when none are named); a mix that would need other tracks is refused."""
    worlds: dict[str, Config] = {}
    for name in cfg.env.scenarios:
        try:
            worlds[name] = from_mapping(Config, merge(to_mapping(cfg), common.scenario_overrides(name)))
        except ConfigError as e:
            raise ConfigError(f"config key 'env.scenarios': scenario {name!r}: {e}") from e
        follows = pipeline_settings(worlds[name])["arm_follows_tool_axis"]
        if follows != pipeline_settings(cfg)["arm_follows_tool_axis"]:
            raise ConfigError(f"config key 'env.scenarios': scenario {name!r} {'makes' if follows else 'stops'} the"
                              " arm follow the tool axis, whose tracks differ from the config's; mix scenarios of"
                              " one arm kind (all actuated or none)")
    return worlds


def single_chunk_graph(graph: TaskGraph, cid: int) -> tuple[TaskGraph, int]:
    """The task graph of chunk ``cid`` alone, printed by its UAV (renumbered 0); and that UAV."""
    slot = graph.schedule.slot(cid)
    task = graph.task(cid)
    one = Slot(cid, 0, slot.depart_s, slot.start_s, slot.end_s, slot.return_s)
    sub = replace(graph, tasks=(replace(task, depends_on=(), transit_s=(task.transit_s[slot.uav],)),),
                  edges=(), conflicts=(), schedule=Schedule(graph.schedule.mode, (one,)),
                  sequential=Schedule("sequential", (one,)), capacities_m3=(graph.capacities_m3[slot.uav],),
                  pads=(graph.pads[slot.uav],))
    return sub, slot.uav


#: the options ``reset`` takes: the chunk (an id of the plan), the scenario (of ``env.scenarios``),
#: the start row of the chunk's track
RESET_OPTIONS = ("chunk", "scenario", "row")


def _checked_options(options: dict | None, scenarios: bool) -> dict:
    """``reset``'s options, refused by name when unknown or of the wrong kind."""
    options = dict(options or {})
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        raise ValueError(f"unknown reset option {unknown[0]!r} (known: {', '.join(RESET_OPTIONS)})")
    for key in ("chunk", "row"):
        v = options.get(key)
        if key in options and not is_integer(v):
            raise TypeError(f"reset option {key} must be an integer, got {v!r}")
    if "scenario" in options and not scenarios:
        raise ValueError(f"reset option scenario={options['scenario']!r} needs env.scenarios (a world drawn"
                         " per episode); this env flies one scenario")
    return options


def _sets_control_mode(kwargs: dict) -> bool:
    """Whether the env's keywords name ``env.control_mode`` anywhere: as a keyword, in ``env=`` or
    ``overrides``, or in the ``config`` (a Config always holds one; a mapping or YAML file where it sets it)."""
    from collections.abc import Mapping
    from pathlib import Path

    def names(m: Any) -> bool:
        return isinstance(m, Mapping) and isinstance(m.get("env"), Mapping) and "control_mode" in m["env"]

    if "control_mode" in kwargs or (isinstance(kwargs.get("env"), Mapping) and "control_mode" in kwargs["env"]):
        return True
    base = kwargs.get("config")
    if names(kwargs.get("overrides")) or isinstance(base, Config) or names(base):
        return True
    if isinstance(base, (str, Path)) and Path(base).expanduser().is_file():
        import yaml

        try:
            return names(read_yaml(Path(base).expanduser()))
        except (OSError, yaml.YAMLError):
            return False  # the config loader reports the file's problem
    return False


class AerialPrintEnv(gym.Env):
    """One UAV printing one chunk; the agent's action is a residual on its SE(3) controller."""

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 25}

    def __init__(self, **kwargs: Any) -> None:
        kwargs = dict(kwargs)
        if not _sets_control_mode(kwargs):  # this env's default: the agent's action is a residual
            kwargs["overrides"] = merge({"env": {"control_mode": "residual"}}, kwargs.get("overrides") or {})
        cfg, extra = common.resolve_config(kwargs, ENV_KEYWORDS)
        self.render_mode = extra.get("render_mode")
        if self.render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None,"
                             f" got {self.render_mode!r}")
        self._viewer = None
        self.config = cfg
        self.pool: StructurePool | None = None
        self.structure: Structure | None = None
        if cfg.env.structures:  # a structure drawn per reset: its assets come from the pool
            given = sorted(k for k in ("plan", "toolpaths", "graph", "assets") if extra.get(k) is not None)
            if given:
                raise ConfigError(f"env.structures draws each episode's structure; the keyword {given[0]!r}"
                                  " gives one plan: use one or the other")
            if cfg.env.chunk >= 0:
                raise ConfigError(f"env.chunk={cfg.env.chunk} names a chunk of one plan; with env.structures"
                                  " each structure has its own chunks: leave env.chunk at -1")
            check_structures(cfg)
            self.pool = StructurePool(cfg)
            self.assets: WorldAssets | None = None
            self.chunk_ids: list[int] = []
        else:
            # ``assets=``: built ones shared (the batched vector env's copies of this env share one set)
            self.assets = extra["assets"] if extra.get("assets") is not None else make_assets(cfg, extra)
            self.chunk_ids = [t.id for t in self.assets.graph.tasks]
            if cfg.env.chunk >= 0 and cfg.env.chunk not in self.chunk_ids:
                raise ValueError(f"env.chunk={cfg.env.chunk} is not a chunk of the plan (ids: {self.chunk_ids})")
        self.worlds = scenario_configs(cfg)  # name -> the config of each scenario drawn per reset
        self.scenario = cfg.scenario.name
        self.observation_space = spaces.Box(-np.inf, np.inf, (obs_dim(cfg.env),), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32)
        # the chunk simulators: the one this env flies (``_held``: key and entry) and the idle ones on
        # the shelf, its own (every one built is kept) or the batched env's, shared by its sub-envs
        self._own_shelf = extra.get("shelf") is None
        self._shelf: SimShelf = SimShelf() if self._own_shelf else extra["shelf"]
        self._held: tuple[Any, tuple[FleetSim, dict[int, PathDistance], RewardTracker]] | None = None
        self.sim: FleetSim | None = None
        self._ended = False  # the episode has ended: step() refuses until reset()
        self.dt = 1.0 / cfg.env.policy_rate_hz
        self.memory = ObservationMemory(1, cfg.env, self.dt, cfg.flight.kx)
        self.shaping = ActionShaping(1, cfg.env, self.dt)  # the residual's low-pass, the action-rate term
        self.time_limit = cfg.env.max_episode_s if cfg.env.max_episode_s > 0 else np.inf

    def _sim_for(self, cid: int, world: str | None = None) -> tuple[FleetSim, dict[int, PathDistance], RewardTracker]:
        """The simulator of one chunk (in scenario ``world`` of ``env.scenarios``): the one flown last if
        it is that chunk's, else one off the shelf (the one flown last goes onto it), else a new one."""
        key = (self.assets.key, cid) if self.pool is not None else cid
        base = self.config if world is None else self.worlds[world]
        if world is not None:
            key = (world, key)
        if self._held is not None and self._held[0] == key:
            return self._held[1]
        if self._held is not None:
            self._shelf.put(*self._held)
            self._held = None
        entry = self._shelf.take(key)
        if entry is None:
            graph, uav = single_chunk_graph(self.assets.graph, cid)
            cap_l = graph.capacities_m3[0] * 1e3
            fleet = to_mapping(base.fleet)
            fleet.update(count=1, capacity_l=[cap_l])
            cfg = from_mapping(Config, merge(to_mapping(base), {"fleet": fleet}))
            meshes = {c.id: c.mesh for c in self.assets.plan.chunks}
            sim = FleetSim(cfg, graph, {cid: self.assets.tracks[cid]}, meshes)
            paths = {cid: PathDistance(self.assets.toolpaths[cid], cfg.slicer.bead_width)}
            entry = (sim, paths, RewardTracker(sim, paths, cfg.env))
        self._held = (key, entry)
        return entry

    @property
    def simulators_kept(self) -> int:
        """How many chunk simulators this env holds: the one it flies and, on its own shelf, the idle."""
        return (self._held is not None) + (len(self._shelf) if self._own_shelf else 0)

    def _draw_structure(self, rng: np.random.Generator) -> None:
        """Draw this episode's structure and take its assets from the pool (built when new); the
        simulators of structures the pool has evicted are closed."""
        self.structure = draw_structure(self.config, rng)
        self.assets = self.pool.get(self.structure)
        self.chunk_ids = [t.id for t in self.assets.graph.tasks]
        def evicted(key: Any) -> bool:
            return (key[1] if self.worlds else key)[0] not in self.pool

        self._shelf.evict(evicted)
        if self._held is not None and evicted(self._held[0]):
            if self.sim is self._held[1][0]:
                self.sim = None
            self._held[1][0].close()
            self._held = None

    def _start_row(self, cid: int, rng: np.random.Generator) -> int:
        """The track row where the episode starts (per ``env.start``)."""
        mode = self.config.env.start
        if mode == "beginning":
            return 0
        tp = self.assets.toolpaths[cid]
        seg = self.assets.tracks[cid].rows[:, SEGMENT].astype(np.int64)
        ext = np.flatnonzero(tp.extruding)
        if mode == "layer":
            layers = np.unique(tp.layer[ext])
            layer = rng.choice(layers)
            first = int(np.flatnonzero(tp.layer == layer)[0])
        else:
            first = int(rng.choice(ext))
        rows = np.flatnonzero(seg >= first)
        return int(rows[0]) if len(rows) else 0

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        rng = self.np_random
        options = _checked_options(options, bool(self.worlds))
        if self.pool is not None:
            self._draw_structure(rng)
        world = None
        if self.worlds:  # this episode's scenario, drawn before the chunk
            names = list(self.worlds)
            world = str(options.get("scenario", names[int(rng.integers(len(names)))]))
            if world not in self.worlds:
                raise ValueError(f"scenario {world!r} is not one of env.scenarios ({names})")
            self.scenario = self.worlds[world].scenario.name
        cid = int(options.get("chunk", self.config.env.chunk))
        if cid < 0:
            cid = int(rng.choice(self.chunk_ids))
        if cid not in self.chunk_ids:
            raise ValueError(f"chunk {cid} is not a chunk of the plan (ids: {self.chunk_ids})")
        sim, paths, tracker = self._sim_for(cid, world)
        self.sim, self.paths, self.tracker, self.cid = sim, paths, tracker, cid
        rows = len(self.assets.tracks[cid].rows)
        row = int(options["row"]) if "row" in options else self._start_row(cid, rng)
        if not 0 <= row < rows:
            raise ValueError(f"reset option row={row} is outside chunk {cid}'s track (rows 0 to {rows - 1})")
        tp = self.assets.toolpaths[cid]
        seg = int(self.assets.tracks[cid].rows[row, SEGMENT])
        before = {c: self.assets.toolpaths[c] for c in self._below(cid)}
        if seg > 0:
            before[cid] = tp.select(np.arange(len(tp)) < seg)
        sim.reset(int(rng.integers(2**31)), print_start={0: (cid, row)}, prelaid=before)
        tracker.reset()
        self.first_segment = max(seg, 0)
        self._t0 = sim.time
        self._s0 = max(float(sim.reference_rows()[0, PATH_S]), 0.0)
        self.memory.reset()
        self.shaping.reset()
        self._ended = False
        if self.pool is not None:
            self.pool.save(self.assets)  # with the track just built, if it was
        return self._obs(), self._info()

    def _below(self, cid: int) -> list[int]:
        import networkx as nx

        return sorted(nx.ancestors(self.assets.graph.graph(), cid))

    def _obs(self) -> np.ndarray:
        return observations(self.sim, self.config.env, np.array([0]), self.memory)[0]

    def _info(self) -> dict:
        sim = self.sim
        code = Failure(int(sim.failure[0]))
        return {"phase": Phase(int(sim.mission.phase[0])).name.lower(), "chunk": self.cid,
                "failure": code.reason if code != Failure.NONE else "", "time_s": sim.time,
                "segment": int(sim.segment()[0]),
                **({"structure": self.structure.to_info(self.assets.key)} if self.structure is not None else {}),
                **({"scenario": self.scenario} if self.worlds else {})}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        a = self.checked_action(action)
        u = None
        if a is not None:
            env = self.config.env
            # what the controller receives (a unless shaped)
            u = self.shaping.apply(a, self.memory.error, self.memory.force)
            out = self.sim.step(u[:, ACTION_ACC] * env.residual_acceleration, u[:, ACTION_POS] * env.residual_position,
                                self.shaping.tick_feed_forward)
        else:
            out = self.sim.step()
        return self.after_sim_step(a, out, u)

    def checked_action(self, action: Any) -> np.ndarray | None:
        """The validated action (1, 6) the step applies (None in classical mode: ignored)."""
        if self.sim is None:
            raise RuntimeError("step() called before reset()")
        if self._ended:
            raise RuntimeError("step() called after the episode ended (terminated or truncated); call reset()")
        env = self.config.env
        return check_action(action, env, "the agent")[None, :] if env.control_mode == "residual" else None

    def after_sim_step(self, a: np.ndarray | None, out: dict, applied: np.ndarray | None = None
                       ) -> tuple[np.ndarray, float, bool, bool, dict]:
        """The step's result once the simulator has advanced with action ``a`` (the residual
        ``applied``, None: ``a`` itself) and reported ``out``."""
        self.memory.update(self.sim, a if applied is None else applied)
        failed = np.zeros(1, bool)
        failed[out["failed"]] = True
        rate = self.shaping.rate_term(a) if a is not None else None
        reward, dev, terms = self.tracker.step(out["beads"], failed, rate)
        sim = self.sim
        terminated = bool(failed[0] or sim.nan_reason or sim.mission.phase[0] != Phase.PRINT)
        truncated = bool(not terminated and sim.time - self._t0 >= self.time_limit - 1e-9)
        self._ended = terminated or truncated
        info = self.step_info(float(dev[0]), {name: float(value[0]) for name, value in terms.items()},
                              terminated or truncated)
        if self.render_mode == "human":
            self.render()
        return self._obs(), float(reward[0]), terminated, truncated, info

    def step_info(self, deviation: float, terms: dict[str, float], ended: bool) -> dict:
        """A step's ``info`` from its mean bead deviation (NaN: no bead) and reward terms; with the
        episode's ``metrics`` when it ``ended`` (the batched vector env builds its ended lanes' so)."""
        sim = self.sim
        info = self._info()
        info["deviation"] = deviation if np.isfinite(deviation) else 0.0
        for name, value in terms.items():
            info["reward_" + name] = value
        if sim.nan_reason:
            info["failure"], info["nan_reason"] = "nan_state", sim.nan_reason
        if ended:
            info["metrics"] = self.metrics()
        return info

    def metrics(self) -> dict:
        """The episode's beads against the G-code moves its reference went through."""
        sim = self.sim
        sim.finish()
        dep = sim.deposition
        tp = self.assets.toolpaths[self.cid]
        last = max(int(sim.segment()[0]), self.first_segment)
        if sim.mission.phase[0] != Phase.PRINT and not sim.failure[0]:
            last = len(tp) - 1
        idx = np.arange(len(tp))
        moves = (idx >= self.first_segment) & (idx <= last)
        mine = dep.uav >= 0
        w = self.config.slicer.bead_width
        env = self.config.env
        s1 = float(sim.reference_rows()[0, PATH_S])
        if s1 < 0 or sim.mission.phase[0] != Phase.PRINT:  # finished: the whole rest of the chunk
            s1 = float(np.where(tp.extruding, tp.length, 0.0).sum())
        if (moves & tp.extruding).any() and s1 > self._s0 + 1e-9:
            plan = {self.cid: PathDistance(tp, w, moves=moves, arc=(self._s0, s1))}
            per, total = print_metrics(plan, dep.centre[mine], dep.volume[mine], dep.time[mine], dep.chunk[mine], w,
                                       ref=dep.ref[mine], unsupported=dep.unsupported[mine], spacing=dep.spacing,
                                       within_mm=env.within_mm, coverage_mm=env.coverage_mm)
            out = total.to_json()
        else:
            out = {k: 0.0 for k in METRIC_KEYS_OF_PRINT}
            out.update({within_key(mm): 0.0 for mm in env.within_mm})
            out["beads"] = int(mine.sum())
        out["crashes"] = int(sim.failure[0] != Failure.NONE or bool(sim.nan_reason))  # a NaN state ends it as a crash
        out["sim_time_s"] = float(sim.time - self._t0)
        return out

    def render(self) -> np.ndarray | None:
        if self.render_mode is None or self.sim is None:
            return None
        env = self.config.env
        if self.render_mode == "human":  # the live 3D view in the browser, as the fleet env's
            from ..viewer.live import LiveView

            if self._viewer is None:
                self._viewer = LiveView(self.sim, {c.id: c.mesh for c in self.assets.plan.chunks},
                                        port=env.viewer_port)
            self._viewer.attach(self.sim)
            self._viewer.update()
            return None
        return self.sim.render(env.render_width, env.render_height)

    def close(self) -> None:
        if self._held is not None:
            self._held[1][0].close()
            self._held = None
        if self._own_shelf:
            self._shelf.close()
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
