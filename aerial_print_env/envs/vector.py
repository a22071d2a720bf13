"""``AerialPrint-v0`` batched: N independent single-UAV episodes flown as N UAVs of one MuJoCo world.

``gym.make_vec("AerialPrint-v0", num_envs=N, vectorization_mode="vector_entry_point")`` (or
:class:`AerialPrintVectorEnv` directly) takes the single env's keywords. Each of the N sub-envs is
an :class:`~aerial_print_env.envs.single.AerialPrintEnv` for its bookkeeping (chunk and start drawn
per episode from its own seed, deposition, material, failures, reference, observation, reward,
info), while their simulators' physics runs in one :class:`~aerial_print_env.sim.batch.BatchWorld`:
one compiled control tick and one ``mj_step`` per controller tick for all of them. The sub-envs
do not see each other (contacts are off and no rotor wake crosses sub-envs, so their UAVs may share
one place, ``env_spacing`` 0 m, the default; each is read in its own frame; wind gusts and sensor
noise come from each sub-env's own generator), so sub-env i's trajectory is the
single env's for the same seed (``tests/envs/test_vector.py``): to 1e-9 by default, where the world
hands MuJoCo each UAV's rotor wrench as one collective thrust and the rotors' torques
(``env.batch_rotor_wrench: collective``, :mod:`~aerial_print_env.sim.mjcf`: the same wrench, rounded
differently, and a world of many UAVs steps faster; 1e-7 in ``windy``), bit for bit with a site per
rotor as the single env has (``sites``) at the default spacing; to 1e-9 with a spacing (``disturbed``).

A step does what each sub-env's ``after_sim_step`` does for all lanes at once, with the same
per-lane arithmetic: one fold of the observation memory (the sub-envs' memories view its rows), one
reward call (:func:`~aerial_print_env.envs.reward.step_rewards`, every lane's beads scored together),
one observation block (:func:`~aerial_print_env.envs.observation.observations_of`) and the infos
built as Gymnasium's arrays; only a lane whose episode ends goes through its sub-env (its final
observation, its info with the episode's metrics, its reset).

Autoreset: ``AutoresetMode.SAME_STEP`` (``metadata["autoreset_mode"]``), as Stable-Baselines3
expects: a sub-env whose episode ends is reset within the same ``step``; the returned observation
is the new episode's first, and ``info["final_obs"]`` / ``info["final_info"]`` (masks
``info["_final_obs"]``, ``info["_final_info"]``) hold the ended episode's last observation and
info. Seeds: ``reset(seed=s)`` seeds sub-env i with ``s + i``; a list gives one seed per sub-env.
``render()`` renders sub-env ``render_env`` (default 0) with ``render_mode``.

Memory: the sub-envs share one shelf of idle chunk simulators (:mod:`~aerial_print_env.envs.sim_shelf`),
so the env holds, per chunk, only as many simulators as lanes ever flew it at once, not one per lane
and chunk; ``idle_simulators`` caps the idle ones per chunk (default None: no cap, nothing rebuilt;
1: about N + chunks simulators, each lane that finds none idle builds one) (``benchmarks/vector_memory.py``).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..config import ConfigError
from ..sim.batch import BatchWorld
from ..sim.failures import Failure
from ..sim.fleet_state import S_NOZZLE
from ..sim.metrics import PathDistance, PathSet
from ..sim.mission import Phase
from ..sim.references import NOZZLE, PATH_S, segment_from_rows
from ..sim.tick import RES_ACC, RES_POS, RES_WIDTH
from .action_shaping import ActionShaping
from .common import ACTION_ACC, ACTION_DIM, ACTION_POS, is_integer
from .observation import ObservationMemory, lookahead_ticks, observations_of
from .reward import REWARD_TERMS, step_rewards
from .sim_shelf import SimShelf
from .single import AerialPrintEnv

_PRINT, _NONE = int(Phase.PRINT), int(Failure.NONE)
_PRINTING = Phase.PRINT.name.lower()  # the phase in the info of a lane whose episode goes on


class AerialPrintVectorEnv(VectorEnv):
    """N single-UAV episodes in one MuJoCo world, stepped together (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 25, "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int = 1, *, render_env: int = 0, env_spacing: float = 0.0,
                 idle_simulators: int | None = None, **kwargs: Any) -> None:
        self.envs: list[AerialPrintEnv] = []  # nothing for close() if the checks below refuse
        self.shelf: SimShelf | None = None
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if not 0 <= render_env < num_envs:
            raise ValueError(f"render_env must index one of the {num_envs} sub-envs, got {render_env!r}")
        # the sub-envs' idle chunk simulators, shared: at most ``idle_simulators`` per chunk (None: all)
        if idle_simulators is not None and not (is_integer(idle_simulators) and idle_simulators >= 0):
            raise ValueError(f"idle_simulators must be None (keep every idle simulator) or an integer >= 0,"
                             f" got {idle_simulators!r}")
        self.shelf = SimShelf(idle_simulators)
        kwargs = dict(kwargs, shelf=self.shelf)
        self.render_mode = kwargs.pop("render_mode", None)
        self.render_env = int(render_env)
        first = AerialPrintEnv(**kwargs, render_mode=self.render_mode if render_env == 0 else None)
        if first.config.env.structures:
            first.close()
            raise ConfigError("the batched vector env flies one plan's tracks in one world; env.structures"
                              f" ({list(first.config.env.structures)}) is supported by the single env only")
        if first.config.env.scenarios:
            first.close()
            raise ConfigError("the batched vector env flies one world for all its lanes; env.scenarios"
                              f" ({list(first.config.env.scenarios)}) is supported by the single env only")
        kwargs["assets"] = first.assets
        self.envs = [first] + [AerialPrintEnv(**kwargs, render_mode=self.render_mode if i == render_env else None)
                               for i in range(1, int(num_envs))]
        self.num_envs = int(num_envs)
        self.config = first.config
        self.env_spacing = float(env_spacing)
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.world: BatchWorld | None = None
        self._residual = np.zeros((self.num_envs, RES_WIDTH))
        # the lanes' reward state (path position and chunk before the step) and episode start times;
        # their observation memory, whose rows the sub-envs' memories view
        n = self.num_envs
        self._s, self._chunk, self._t0 = np.zeros(n), np.zeros(n, np.int64), np.zeros(n)
        self._cid = np.zeros(n, np.int64)  # each lane's episode chunk
        self._time_limit = first.time_limit
        self.memory = ObservationMemory(n, self.config.env, first.dt, self.config.flight.kx)
        self.shaping = ActionShaping(n, self.config.env, first.dt)
        for i, env in enumerate(self.envs):
            env.memory.error, env.memory.action = self.memory.error[i:i + 1], self.memory.action[i:i + 1]
            env.memory.force = self.memory.force[i:i + 1]
            env.shaping.applied, env.shaping.last = self.shaping.applied[i:i + 1], self.shaping.last[i:i + 1]
        # every chunk's extrusion path, to score all lanes' beads in one call
        w = self.config.slicer.bead_width
        self._paths = PathSet({c: PathDistance(first.assets.toolpaths[c], w) for c in first.chunk_ids})
        self._step_keys = ("deviation", *("reward_" + t for t in REWARD_TERMS))
        self._info_template: tuple | None = None

    def _load(self, i: int) -> None:
        """Fly sub-env ``i``'s freshly reset simulator in the world; take over its reward state."""
        env = self.envs[i]
        sim = env.sim
        if self.world is None:
            self.world = BatchWorld(sim, self.num_envs, self.envs[0].assets.tracks, self.env_spacing,
                                    self.config.env.batch_rotor_wrench)
            self._w, self._bead_area = env.tracker.w, env.tracker.bead_area
            self._tilt = float(sim.config.fleet.arm.tilt)
            self._capacity = np.ones(self.num_envs)
        self.world.load(i, sim)
        self._s[i], self._chunk[i] = env.tracker._s[0], env.tracker._chunk[0]
        self._t0[i], self._capacity[i], self._cid[i] = env._t0, sim.capacity[0], env.cid

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict | None = None) -> tuple[np.ndarray, dict]:
        """Reset every sub-env (seeds ``seed + i``, or one per sub-env from a list)."""
        if seed is None or is_integer(seed):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            try:
                seeds = list(seed)
            except TypeError:
                raise TypeError(f"seed must be None, an integer or one seed per sub-env, got {seed!r}") from None
            if len(seeds) != self.num_envs:
                raise ValueError(f"reset needs one seed per sub-env ({self.num_envs}), got {len(seeds)}")
            bad = [x for x in seeds if x is not None and not is_integer(x)]
            if bad:
                raise TypeError(f"each sub-env's seed must be None or an integer, got {bad[0]!r}")
            seeds = [None if x is None else int(x) for x in seeds]
        obs, infos = [], {}
        for i, (env, s) in enumerate(zip(self.envs, seeds)):
            o, info = env.reset(seed=s, options=options)
            self._load(i)
            obs.append(o)
            infos = self._add_info(infos, info, i)
        return np.stack(obs), infos

    def _actions(self, actions: Any) -> np.ndarray | None:
        """The validated actions (N, 6) float64 as each sub-env checks its own (None: classical mode)."""
        env = self.config.env
        if env.control_mode != "residual":
            return None
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, ACTION_DIM):
            raise ValueError(f"actions must have shape ({self.num_envs}, {ACTION_DIM}), got {a.shape}")
        if not np.abs(a).max() <= 1.0:  # NaN and inf too; the sub-env's own check names the problem
            a = np.stack([self.envs[i].checked_action(a[i])[0] for i in range(self.num_envs)])
        return a

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """One policy step of every sub-env; ended episodes reset in the same step (SAME_STEP).

        What each sub-env's ``after_sim_step`` does, for all lanes at once: one memory fold, one
        reward call, one observation block, the infos built as arrays; only the lanes whose episode
        ends go through their sub-env (final observation and info, metrics, reset)."""
        if self.world is None:
            raise RuntimeError("step() called before reset()")
        a = self._actions(actions)
        residual = u = None
        if a is not None:
            env = self.config.env
            # what the controllers receive (a unless shaped)
            u = self.shaping.apply(a, self.memory.error, self.memory.force)
            residual = self._residual
            residual[:, RES_ACC] = u[:, ACTION_ACC] * env.residual_acceleration
            residual[:, RES_POS] = u[:, ACTION_POS] * env.residual_position
        world = self.world
        reports = world.step(residual, self.shaping.tick_feed_forward if a is not None else 0.0)
        n, envs, sims = self.num_envs, self.envs, world.sims
        failed, time_s = world.failed.copy(), world.time.copy()
        terminated = failed | world.nan | (world.phase != _PRINT)
        truncated = ~terminated & (time_s - self._t0 >= self._time_limit - 1e-9)
        ended = np.flatnonzero(terminated | truncated)
        rows = world.reference_rows()
        for i in ended:  # a print that ended has moved its lane on to another track
            world.sync(i)
            rows[i] = sims[i].reference_rows()[0]
        meas = world.measured
        self.memory.fold(meas.nozzle, rows[:, NOZZLE], u,
                         world.external_acceleration() if self.config.env.observe_disturbance else None)
        block = world.bead_block  # every lane's new beads, when they are all the world's (the usual step)
        beads = [] if block is not None else [(i, r["beads"]) for i, r in enumerate(reports) if len(r["beads"])]
        if beads:
            parts = []
            for i, b in beads:
                dep = sims[i].deposition
                parts.append((dep.centre[b], dep.chunk[b], np.where(dep.uav[b] >= 0, i, -1), dep.volume[b], dep.ref[b]))
            block = tuple(np.concatenate(p) for p in zip(*parts))
        chunk = world.chunk.copy()
        alive = world.failure == _NONE
        st = world.state
        rewards, dev, terms = step_rewards(self.config.env, self._w, self._bead_area, self._paths, block, rows,
                                           self._s, chunk, self._chunk, alive, st[:, S_NOZZLE], failed,
                                           self.shaping.rate_term(a) if a is not None else None)
        self._s, self._chunk = rows[:, PATH_S], chunk
        cfg = self.config.env
        L = cfg.lookahead_points
        ahead = world.reference_nozzle(lookahead_ticks(L, cfg.lookahead_dt, sims[0].dt)) if L else np.zeros((n, 0, 3))
        obs = observations_of(meas, rows, ahead, self._tilt, world.material, self._capacity, cfg, slice(None),
                              self.memory)
        infos = self._step_infos(time_s, rows, dev, terms)
        for i in ended:
            env = envs[i]
            final = env.step_info(float(dev[i]), {k: float(v[i]) for k, v in terms.items()}, True)
            infos = self._add_info(infos, {"final_obs": env._obs(), "final_info": final}, i)
            o, info = env.reset()
            self._load(i)
            obs[i] = o
            for key, value in info.items():
                infos[key][i] = value
            for key in self._step_keys:
                infos["_" + key][i] = False
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terminated, truncated, infos

    def _step_infos(self, time_s: np.ndarray, rows: np.ndarray, dev: np.ndarray, terms: dict[str, np.ndarray]) -> dict:
        """The step's infos as Gymnasium's ``_add_info`` would merge each sub-env's, built as arrays
        directly: a lane whose episode goes on is printing and has not failed (an ended lane's keys
        come from its reset)."""
        if self._info_template is None:  # the constant columns, copied per step
            n = self.num_envs
            names, failure = np.empty(n, object), np.empty(n, object)
            names[:], failure[:] = _PRINTING, ""
            self._info_template = (names, failure, np.ones(n, bool))
        names, failure, every = self._info_template
        infos = {"phase": names.copy(), "chunk": self._cid.copy(), "failure": failure.copy(),
                 "time_s": time_s, "segment": segment_from_rows(rows),
                 "deviation": np.where(np.isfinite(dev), dev, 0.0)}
        for name, value in terms.items():
            infos["reward_" + name] = np.array(value, np.float64)
        infos.update({"_" + key: every.copy() for key in infos})
        return infos

    def render(self) -> np.ndarray | None:
        """Sub-env ``render_env``'s frame (its ``render_mode``), its simulator synced first."""
        if self.world is not None:
            self.world.sync(self.render_env)
        return self.envs[self.render_env].render()

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call method (or read attribute) ``name`` of every sub-env."""
        out = []
        for env in self.envs:
            attr = getattr(env, name)
            out.append(attr(*args, **kwargs) if callable(attr) else attr)
        return tuple(out)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        return tuple(getattr(env, name) for env in self.envs)

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()
        if self.shelf is not None:
            self.shelf.close()

    @property
    def simulators_kept(self) -> int:
        """How many chunk simulators the env holds: one per lane flying and the idle on the shelf."""
        return sum(env.simulators_kept for env in self.envs) + (len(self.shelf) if self.shelf is not None else 0)
