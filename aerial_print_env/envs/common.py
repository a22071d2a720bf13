"""What both environments share: keyword-argument configuration, observations, actions and rewards.

Observation of one agent (float32, ``OBS_DIM = 28 + 3 L`` with L = ``env.lookahead_points``),
vectors in the agent's measured body frame (R^T times the world vector), all from the measured
(possibly noisy) state:

===========  ======================================================================  =======
index        element                                                                 unit
===========  ======================================================================  =======
0:3          nozzle position error: measured nozzle - reference nozzle               m
3:6          body position error: measured body origin - reference body origin       m
6:9          body velocity                                                           m/s
9:12         body velocity error: measured - reference                               m/s
12:21        attitude: rotation matrix body -> world, row-major                      -
21:24        angular velocity (body frame)                                           rad/s
24           arm joint angle minus its set tilt                                      rad
25           arm joint rate                                                          rad/s
26:26+3L     reference nozzle at t + j * lookahead_dt (j = 1..L) - measured nozzle   m
26+3L        extrusion on (1) or off (0) in the reference now                        -
27+3L        material left in the tank / tank capacity                               -
===========  ======================================================================  =======

Optional memory fields follow (``OBS_DIM`` grows by 3 and 6), in this order, each only when enabled:

===========  ======================================================================  =======
+0:3         low-pass filtered nozzle position error (``env.error_filter_s`` > 0):     m
             f_k = f_{k-1} + (1 - exp(-dt / error_filter_s)) (e_k - f_{k-1}), f_0 = 0,
             e_k the measured world-frame nozzle error after policy step k, in the
             measured body frame (an estimate of a slowly varying bias, e.g. the wind);
             with ``env.error_filter_reference = "commanded"``, e_k is taken from the
             reference moved by step k's setpoint offset, a_pos * residual_position +
             a_acc * residual_acceleration / kx (where the residual sent the nozzle)
+0:6         the previous action, a_{k-1} (``env.observe_previous_action``; 0 at reset)  -
===========  ======================================================================  =======

They need an :class:`ObservationMemory` updated by the environment after each step.
:func:`observation_structure` gives this layout by field name for given settings.

Action of one agent (residual mode): Box [-1, 1]^6 (see :class:`~aerial_print_env.config.env.EnvConfig`):
``a[0:3] * residual_acceleration`` is added to the controller's desired acceleration and
``a[3:6] * residual_position`` to its position setpoint (world frame). NaN always raises;
values outside [-1, 1] raise or are clipped, as ``env.action_out_of_bounds`` says.

Reward of agent i for one step (w: bead width; h: layer height; B_i: the beads UAV i laid this
step, v_b a bead's material and d_b its deviation from the planned move it was meant to be, the
move at the reference's path position when its material left the nozzle; e_i: the distance of
UAV i's true nozzle from its reference after the step; ds_i: how far its reference advanced
along the chunk's extrusion path this step)::

    r_i = - reward_deviation * sum_{b in B_i} (v_b / (w h)) / w * d_b / w      (deposition)
          - reward_tracking  * ds_i / w * e_i / w                               (tracking)
          + reward_progress  * sum_{b in B_i} (v_b / (w h)) / w * max(0, 1 - 2 d_b / w)   (progress)
          - crash_penalty    * [UAV i failed this step]                         (failure)

Material and path are both counted in bead widths of planned path (v_b / (w h) is the length of
path a bead's material plans for), so a step that lays the planned material at deviation d
scores about -2 d / w per bead width of path, plus 1 - 2 d / w for the path it stands for (smooth
in d, so that no tolerance makes the reward jump); a step without beads while the reference
extrudes still pays for the nozzle's distance from it and gains no progress.
Each term is returned in ``info`` as ``reward_<name>`` (as Gymnasium's MuJoCo environments do).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from numba import njit

from ..config import CONFIG_DIR, Config, ConfigError, load_config
from ..config.env import EnvConfig
from ..config.schema import merge
from ..sim.kernels import observation_block
from ..sim.metrics import PathDistance
from ..sim.references import BODY, BODY_VEL, EXTRUDING, NOZZLE, PATH_S
from ..sim.world import FleetSim

ACTION_DIM = 6
_SECTIONS = {f.name for f in dataclasses.fields(Config)}
_ENV_KEYS = {f.name for f in dataclasses.fields(EnvConfig)}


def observation_structure(cfg: EnvConfig) -> dict[str, slice]:
    """The named layout of one agent's observation for these settings (the table in the module
    docstring): field name -> slice of the vector. Kernels, actors, docs and tests use it rather
    than offsets written by hand (as Gymnasium's Ant declares ``observation_structure``)."""
    L = cfg.lookahead_points
    layout = {"nozzle_error": slice(0, 3), "body_error": slice(3, 6), "velocity": slice(6, 9),
              "velocity_error": slice(9, 12), "rotation": slice(12, 21), "angular_velocity": slice(21, 24),
              "arm_angle": slice(24, 25), "arm_rate": slice(25, 26), "lookahead": slice(26, 26 + 3 * L),
              "extruding": slice(26 + 3 * L, 27 + 3 * L), "material": slice(27 + 3 * L, 28 + 3 * L)}
    at = 28 + 3 * L
    if cfg.error_filter_s > 0:
        layout["filtered_error"] = slice(at, at + 3)
        at += 3
    if cfg.observe_previous_action:
        layout["previous_action"] = slice(at, at + ACTION_DIM)
    return layout


def memory_dim(cfg: EnvConfig) -> int:
    """Number of optional memory fields in the observation (filtered nozzle error, previous action)."""
    return (3 if cfg.error_filter_s > 0 else 0) + (ACTION_DIM if cfg.observe_previous_action else 0)


def obs_dim(cfg: EnvConfig) -> int:
    return 28 + 3 * cfg.lookahead_points + memory_dim(cfg)


class ObservationMemory:
    """Per-UAV state behind the optional observation fields: filtered nozzle error, previous action.

    ``dt`` is the policy step, ``kx`` the controller's position gain per kg (an acceleration
    residual a moves the nozzle's equilibrium by a / kx).
    """

    def __init__(self, n: int, cfg: EnvConfig, dt: float, kx: float) -> None:
        self.cfg = cfg
        self.alpha = 1.0 - np.exp(-dt / cfg.error_filter_s) if cfg.error_filter_s > 0 else 0.0
        # the nozzle shift an action of 1 commands, per component (setpoint offset; acceleration / kx)
        self.shift = np.r_[np.full(3, cfg.residual_acceleration / kx), np.full(3, cfg.residual_position)]
        self.commanded = cfg.error_filter_reference == "commanded"
        self.error = np.zeros((n, 3))
        self.action = np.zeros((n, ACTION_DIM))

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Forget the past of all UAVs (or of those where ``mask`` holds): they start on the reference."""
        sel = slice(None) if mask is None else np.asarray(mask, bool)
        self.error[sel] = 0.0
        self.action[sel] = 0.0

    def update(self, sim: FleetSim, action: np.ndarray | None) -> None:
        """Fold in the state after one policy step and the action (N, 6) that led to it (None: zero)."""
        if self.alpha > 0:
            e = sim.measured.nozzle - sim.reference_rows()[:, NOZZLE]
            if self.commanded and action is not None:
                shift = action * self.shift
                e = e - shift[:, :3] - shift[:, 3:]
            self.error += self.alpha * (e - self.error)
        self.action[:] = 0.0 if action is None else action

    def features(self, rt: np.ndarray, uavs: np.ndarray) -> np.ndarray:
        """The memory fields (len(uavs), memory_dim) with ``rt`` the (len(uavs), 3, 3) world -> body rotations."""
        parts = []
        if self.alpha > 0:
            parts.append(np.einsum("nij,nj->ni", rt, self.error[uavs]))
        if self.cfg.observe_previous_action:
            parts.append(self.action[uavs])
        return np.concatenate(parts, axis=1) if parts else np.zeros((len(uavs), 0))


def scenario_overrides(scenario: str) -> dict:
    """The ``scenario`` section of ``configs/<name>.yaml`` (or of a YAML file path)."""
    from ..config.schema import read_yaml

    p = Path(scenario)
    path = p if p.suffix in (".yaml", ".yml") else CONFIG_DIR / f"{scenario}.yaml"
    if not path.is_file():
        known = sorted(f.stem for f in CONFIG_DIR.glob("*.yaml")) if CONFIG_DIR.is_dir() else []
        raise ConfigError(f"unknown scenario {scenario!r}: no {path} (known: {', '.join(known)})")
    data = read_yaml(path)
    return {"scenario": data.get("scenario", {})}


def resolve_config(kwargs: Mapping[str, Any], extra_keys: tuple[str, ...] = ()) -> tuple[Config, dict]:
    """A Config from env keyword arguments, and the non-config keywords (``extra_keys``).

    Accepted: ``config`` (YAML path, mapping or Config), ``overrides`` (nested mapping, applied over
    a named scenario), any top-level config section by name (``fleet={...}``; ``scenario`` may also
    be a name such as ``"disturbed"`` or a YAML path), and any ``env`` setting by its own name
    (``control_mode=``).
    Anything else is refused with a ConfigError naming it.
    """
    kwargs = dict(kwargs)
    extras = {k: kwargs.pop(k) for k in extra_keys if k in kwargs}
    base = kwargs.pop("config", None)
    overrides: dict = {}
    if isinstance(kwargs.get("scenario"), str):  # a named scenario is the base that overrides adjust
        overrides = merge(overrides, scenario_overrides(kwargs.pop("scenario")))
    if "overrides" in kwargs:
        ov = kwargs.pop("overrides")
        if ov is not None and not isinstance(ov, Mapping):
            raise ConfigError(f"keyword 'overrides' must be a mapping, got {ov!r}")
        overrides = merge(overrides, ov or {})
    for key in list(kwargs):
        if key in _SECTIONS:
            overrides = merge(overrides, {key: kwargs.pop(key)})
        elif key in _ENV_KEYS:
            overrides = merge(overrides, {"env": {key: kwargs.pop(key)}})
    if kwargs:
        known = sorted({"config", "overrides", *extra_keys, *_SECTIONS, *_ENV_KEYS})
        raise ConfigError(f"unknown keyword {sorted(kwargs)[0]!r} (known: {', '.join(known)})")
    if isinstance(base, Config):
        from ..config.schema import from_mapping, to_mapping

        cfg = from_mapping(Config, merge(to_mapping(base), overrides)) if overrides else base
    elif isinstance(base, Mapping):
        cfg = load_config(None, merge(dict(base), overrides))
    elif base is None:
        cfg = load_config(None, overrides)
    else:
        cfg = load_config(base, overrides)
    return cfg, extras


def check_action(action: Any, cfg: EnvConfig, agent: str) -> np.ndarray:
    """A validated (6,) float64 action: NaN and wrong shapes raise; out-of-range raises or clips."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != (ACTION_DIM,):
        raise ValueError(f"action of {agent} must have shape ({ACTION_DIM},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action of {agent} holds a non-finite value: {a.tolist()}")
    if np.any(np.abs(a) > 1.0):
        if cfg.action_out_of_bounds == "raise":
            raise ValueError(f"action of {agent} is outside [-1, 1]: {a.tolist()}"
                             " (set env.action_out_of_bounds='clip' to clip instead)")
        a = np.clip(a, -1.0, 1.0)
    return a


def observations(sim: FleetSim, cfg: EnvConfig, uavs: np.ndarray,
                 memory: ObservationMemory | None = None) -> np.ndarray:
    """Observations (len(uavs), OBS_DIM) float32 of the given UAVs (see the module docstring)."""
    if memory is None and memory_dim(cfg):
        raise ConfigError(f"env.error_filter_s={cfg.error_filter_s!r} / env.observe_previous_action="
                          f"{cfg.observe_previous_action!r} need an ObservationMemory, which this environment"
                          " does not keep (supported by AerialPrint-v0)")
    meas = sim.measured
    rows = sim.reference_rows()
    L = cfg.lookahead_points
    stride = max(1, int(round(cfg.lookahead_dt / sim.dt)))
    ahead = sim.reference_nozzle(np.arange(1, L + 1) * stride) if L else np.zeros((sim.n, 0, 3))
    out = np.empty((sim.n, 28 + 3 * L))  # the whole fleet in one compiled call, then the asked-for rows
    observation_block(meas.nozzle, meas.position, meas.velocity, meas.rotation, meas.angular_velocity,
                      meas.arm_angle, meas.arm_rate, rows, NOZZLE.start, BODY.start, BODY_VEL.start, EXTRUDING,
                      ahead, float(sim.config.fleet.arm.tilt), sim.material, sim.capacity, out)
    out = out[uavs]
    if memory is not None and memory_dim(cfg):
        out = np.concatenate([out, memory.features(np.swapaxes(meas.rotation[uavs], 1, 2), uavs)], axis=1)
    return out.astype(np.float32)


@njit("void(int64[:], float64[:], float64[:], float64, float64, float64[:, :])", cache=True, nogil=True)
def bead_terms(uav, dist, vol, bead_area, w, acc):  # noqa: ANN001, ANN201
    """Per UAV, over the beads it laid this step (uav < 0 or a NaN deviation: skipped), into
    ``acc`` (4, N): the deposition penalty sum (v / (w h)) / w * d / w, the progress length
    sum (v / (w h)) * max(0, 1 - 2 d / w), the material sum v and sum v d / w (for the mean)."""
    for k in range(uav.shape[0]):
        u, d = uav[k], dist[k]
        if u < 0 or not math.isfinite(d):
            continue
        length = vol[k] / bead_area  # the path length the bead's material plans for
        acc[0, u] += length / w * d / w
        acc[1, u] += length * min(max(1.0 - d / (0.5 * w), 0.0), 1.0)
        acc[2, u] += vol[k]
        acc[3, u] += vol[k] * d / w


#: the terms of the step reward, in the order they are added; ``info["reward_<name>"]`` holds each
REWARD_TERMS: tuple[str, ...] = ("deposition", "tracking", "progress", "failure")


class RewardTracker:
    """Per-UAV step rewards (module docstring): the material laid scored by its correspondence
    deviation, the nozzle's tracking of its reference while it extrudes, the planned path the
    material stands for, counted less the farther it lies, and the failure penalty; kept apart as
    ``REWARD_TERMS``."""

    def __init__(self, sim: FleetSim, paths: dict[int, PathDistance], cfg: EnvConfig) -> None:
        self.sim, self.paths, self.cfg = sim, paths, cfg
        self.w = sim.bead_width
        self.bead_area = sim.bead_width * sim.config.slicer.layer_height  # cross-section of a planned bead
        self.reset()

    def reset(self) -> None:
        rows = self.sim.reference_rows()
        self._s = rows[:, PATH_S].copy()
        self._chunk = self.sim.mission.chunk.copy()

    def step(self, new_beads: np.ndarray, failed: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Rewards (N,), the volume-weighted mean correspondence deviation / w of the beads laid
        (N,) (NaN: no bead), and the reward's terms (name -> (N,)) of this step."""
        n, w, cfg, sim = self.sim.n, self.w, self.cfg, self.sim
        terms = {name: np.zeros(n) for name in REWARD_TERMS}
        mean_dev = np.full(n, np.nan)
        if len(new_beads):
            dep = sim.deposition
            centre, chunk, uav = dep.centre[new_beads], dep.chunk[new_beads], dep.uav[new_beads]
            vol, ref = dep.volume[new_beads], dep.ref[new_beads]
            dist = np.full(len(new_beads), np.nan)
            for cid in set(chunk.tolist()):
                path = self.paths.get(cid)
                if path is not None:
                    sel = chunk == cid
                    dist[sel] = path.corresponding(centre[sel], ref[sel])
            acc = np.zeros((4, n))  # deviation-scored length, progress length, material, material x deviation
            bead_terms(uav.astype(np.int64), dist, vol, self.bead_area, w, acc)
            has = acc[2] > 0
            mean_dev[has] = acc[3][has] / acc[2][has]
            terms["deposition"] = -cfg.reward_deviation * acc[0]
            terms["progress"] = cfg.reward_progress * acc[1] / w
        # tracking: the true nozzle against its reference, per path length the reference advanced
        rows = sim.reference_rows()
        s_now, chunk_now = rows[:, PATH_S], sim.mission.chunk
        advance = s_now - self._s
        moving = (advance > 0) & (chunk_now == self._chunk) & (self._s >= 0)
        if moving.any():
            diff = sim.nozzle - rows[:, NOZZLE]
            err = np.sqrt(np.einsum("ij,ij->i", diff, diff))
            terms["tracking"] = np.where(moving & np.isfinite(err),
                                         -cfg.reward_tracking * (advance / w) * (err / w), 0.0)
        self._s, self._chunk = s_now, chunk_now.copy()
        if failed.any():
            terms["failure"] = np.where(failed, -cfg.crash_penalty, 0.0)
        reward = terms["deposition"] + terms["tracking"] + terms["progress"] + terms["failure"]
        return reward, mean_dev, terms


def episode_metrics(sim: FleetSim, paths: dict[int, PathDistance], chunks: list[int] | None = None
                    ) -> tuple[dict, dict]:
    """Whole-print metrics (with crashes and chunk counts) and per-chunk metrics of the episode."""
    from ..sim.failures import Failure
    from ..sim.metrics import print_metrics

    dep = sim.deposition
    use = paths if chunks is None else {c: paths[c] for c in chunks}
    env = sim.config.env
    per, total = print_metrics(use, dep.centre, dep.volume, dep.time, dep.chunk, sim.bead_width, ref=dep.ref,
                               unsupported=dep.unsupported, spacing=dep.spacing, within_mm=env.within_mm,
                               coverage_mm=env.coverage_mm)
    states = sim.chunk_states()
    crashes = [
        {"uav": int(u), "reason": Failure(int(sim.failure[u])).reason, "time_s": float(sim.failure_time[u]),
         "chunk": int(sim.failure_chunk[u])}
        for u in np.flatnonzero(sim.failure != Failure.NONE)
    ]
    whole = {
        **total.to_json(),
        "crashes": len(crashes),
        "crash_events": crashes,
        "chunks_done": int(sum(s == "done" for s in states.values())),
        "chunks_total": len(states),
        "sim_time_s": float(sim.time),
        "nan_reason": sim.nan_reason,
    }
    per_chunk = {}
    for cid, m in per.items():
        log = sim.mission.log[cid]
        per_chunk[int(cid)] = {**m.to_json(), "uav": log.uav, "state": states[cid],
                               "start_s": None if np.isnan(log.start_s) else log.start_s,
                               "end_s": None if np.isnan(log.end_s) else log.end_s}
    return whole, per_chunk
