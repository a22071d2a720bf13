"""The step reward of an agent and the episode's metrics.

Reward of agent i for one step (w: bead width; h: layer height; B_i: the beads UAV i laid this
step, v_b a bead's material and d_b its deviation from the planned move it was meant to be, the
move at the reference's path position when its material left the nozzle; e_i: the distance of
UAV i's true nozzle from its reference after the step; ds_i: how far its reference advanced
along the chunk's extrusion path this step)::

    r_i = - reward_deviation * sum_{b in B_i} (v_b / (w h)) / w * d_b / w      (deposition)
          - reward_tracking  * ds_i / w * e_i / w                               (tracking)
          + reward_progress  * sum_{b in B_i} (v_b / (w h)) / w * max(0, 1 - 2 d_b / w)   (progress)
          - crash_penalty    * [UAV i failed this step]                         (failure)
          - reward_action_rate * mean_j (a_i,j - a'_i,j)^2                      (action_rate)

(a_i, a'_i: the agent's action this step and the last; the term is 0 unless
``env.reward_action_rate`` is set, :mod:`aerial_print_env.envs.action_shaping`.)

Material and path are both counted in bead widths of planned path (v_b / (w h) is the length of
path a bead's material plans for), so a step that lays the planned material at deviation d
scores about -2 d / w per bead width of path, plus 1 - 2 d / w for the path it stands for (smooth
in d, so that no tolerance makes the reward jump); a step without beads while the reference
extrudes still pays for the nozzle's distance from it and gains no progress.
Each term is returned in ``info`` as ``reward_<name>`` (as Gymnasium's MuJoCo environments do).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..config.env import EnvConfig
from ..sim.metrics import PathDistance, PathSet
from ..sim.references import NOZZLE, PATH_S
from ..sim.world import FleetSim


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


@njit("void(float64[:], float64[:], int64[:], int64[:], boolean[:], float64[:, :], float64[:, :], int64, float64,"
      " float64, float64[:])", cache=True, nogil=True)
def tracking_term(s_now, s_before, chunk_now, chunk_before, alive, nozzle, rows, c_nozzle, coefficient, w, out):  # noqa: ANN001, ANN201
    """Per UAV into ``out`` (N,): the tracking term ``coefficient * (ds / w) * (e / w)`` (coefficient:
    -reward_tracking) of a live UAV whose reference advanced along the same chunk's path (ds > 0
    from a known position), e the distance of its true ``nozzle`` from the reference row's (columns
    ``c_nozzle:c_nozzle+3``); 0 for the others and for a non-finite e. The numpy formulation's
    arithmetic, operation for operation (the squared distance summed as ``np.einsum`` sums it)."""
    for i in range(out.shape[0]):
        advance = s_now[i] - s_before[i]
        out[i] = 0.0
        if advance > 0 and chunk_now[i] == chunk_before[i] and s_before[i] >= 0 and alive[i]:
            d0 = nozzle[i, 0] - rows[i, c_nozzle]
            d1 = nozzle[i, 1] - rows[i, c_nozzle + 1]
            d2 = nozzle[i, 2] - rows[i, c_nozzle + 2]
            err = math.sqrt((d0 * d0 + d2 * d2) + d1 * d1)
            if math.isfinite(err):
                out[i] = coefficient * (advance / w) * (err / w)


#: the terms of the step reward, in the order they are added; ``info["reward_<name>"]`` holds each
REWARD_TERMS: tuple[str, ...] = ("deposition", "tracking", "progress", "failure", "action_rate")


class RewardTracker:
    """Per-UAV step rewards (module docstring): the material laid scored by its correspondence
    deviation, the nozzle's tracking of its reference while it extrudes, the planned path the
    material stands for, counted less the farther it lies, and the failure penalty; kept apart as
    ``REWARD_TERMS``."""

    def __init__(self, sim: FleetSim, paths: dict[int, PathDistance], cfg: EnvConfig) -> None:
        self.sim, self.paths, self.cfg = sim, paths, cfg
        self._paths = PathSet(paths)  # every chunk's path, for one compiled call per step
        self.w = sim.bead_width
        self.bead_area = sim.bead_width * sim.config.slicer.layer_height  # cross-section of a planned bead
        self.reset()

    def reset(self) -> None:
        rows = self.sim.reference_rows()
        self._s = rows[:, PATH_S].copy()
        self._chunk = self.sim.mission.chunk.copy()

    def step(self, new_beads: np.ndarray, failed: np.ndarray, action_rate: np.ndarray | None = None
             ) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Rewards (N,), the volume-weighted mean correspondence deviation / w of the beads laid
        (N,) (NaN: no bead), and the reward's terms (name -> (N,)) of this step; ``action_rate``:
        that term (N,) from :class:`~aerial_print_env.envs.action_shaping.ActionShaping` (None: 0)."""
        sim = self.sim
        beads = None
        if len(new_beads):
            dep = sim.deposition
            beads = (dep.centre[new_beads], dep.chunk[new_beads], dep.uav[new_beads].astype(np.int64),
                     dep.volume[new_beads], dep.ref[new_beads])
        # tracking: the true nozzle against its reference, per path length the reference advanced
        rows = sim.reference_rows()
        chunk_now = sim.mission.chunk
        out = step_rewards(self.cfg, self.w, self.bead_area, self._paths, beads, rows, self._s, chunk_now,
                           self._chunk, sim.alive, sim.nozzle, failed, action_rate)  # a wreck tracks nothing
        self._s, self._chunk = rows[:, PATH_S], chunk_now.copy()
        return out


def step_rewards(cfg: EnvConfig, w: float, bead_area: float, paths: PathSet,
                 beads: tuple[np.ndarray, ...] | None, rows: np.ndarray, s_before: np.ndarray, chunk_now: np.ndarray,
                 chunk_before: np.ndarray, alive: np.ndarray, nozzle: np.ndarray, failed: np.ndarray,
                 action_rate: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """:meth:`RewardTracker.step` of N UAVs from the step's beads (centre, chunk, owner (the UAV's
    index, < 0: none), volume, ref; None: no bead), the reference rows (N, width) after the step and
    the path positions and chunks before it, the true nozzles, liveness and failures (N,): the
    batched vector env scores all its lanes with one call."""
    n = len(rows)
    block = np.zeros((len(REWARD_TERMS) + 1, n))  # the terms, and the mean deviation
    terms = dict(zip(REWARD_TERMS, block))
    mean_dev = block[-1]
    mean_dev.fill(np.nan)
    if beads is not None:
        centre, chunk, owner, vol, ref = beads
        dist = paths.deviations(centre, chunk, ref)  # bead_deviations' numbers
        acc = np.zeros((4, n))  # deviation-scored length, progress length, material, material x deviation
        bead_terms(owner, dist, vol, bead_area, w, acc)
        has = acc[2] > 0
        mean_dev[has] = acc[3][has] / acc[2][has]
        terms["deposition"] = -cfg.reward_deviation * acc[0]
        terms["progress"] = cfg.reward_progress * acc[1] / w
    tracking_term(rows[:, PATH_S], s_before, chunk_now, chunk_before, alive, nozzle, rows, NOZZLE.start,
                  -cfg.reward_tracking, w, terms["tracking"])
    if failed.any():
        terms["failure"] = np.where(failed, -cfg.crash_penalty, 0.0)
    reward = terms["deposition"] + terms["tracking"] + terms["progress"] + terms["failure"]
    if action_rate is not None:  # added only when on: the reward without it stays bit for bit as it was
        terms["action_rate"] = action_rate
        reward = reward + action_rate
    return reward, mean_dev, terms


def tool_axis_metrics(sim: FleetSim) -> dict:
    """RMS and largest angle (degrees) between the flown and the planned tool axis over the
    extruding samples of the episode (once per policy step; :meth:`FleetSim._score_axis`)."""
    n = int(sim.axis_count.sum())
    return {"tool_axis_rms_deg": float(np.sqrt(sim.axis_sq.sum() / n)) if n else 0.0,
            "tool_axis_max_deg": float(sim.axis_max.max()) if n else 0.0}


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
         "chunk": int(sim.failure_chunk[u]), "hit": int(sim.failure_other[u])}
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
        **tool_axis_metrics(sim),
    }
    per_chunk = {}
    for cid, m in per.items():
        log = sim.mission.log[cid]
        per_chunk[int(cid)] = {**m.to_json(), "uav": log.uav, "state": states[cid],
                               "start_s": None if np.isnan(log.start_s) else log.start_s,
                               "end_s": None if np.isnan(log.end_s) else log.end_s}
    return whole, per_chunk
