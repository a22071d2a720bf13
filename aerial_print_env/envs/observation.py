"""One agent's observation: its named layout, the compiled block that fills it, and its memory fields.

Observation of one agent (float32), vectors in the agent's measured body frame (R^T times the
world vector), all from the measured (possibly noisy) state. The fields, in order, are declared
once in :data:`FIELDS` (name, width, meaning, unit); :func:`observation_structure` gives the
slice of each for given settings, the kernel :func:`observation_block` writes them at offsets
taken from the same declaration, and the README's table is generated from it
(:func:`observation_table`, ``python docs/observation_table.py``).

The lookahead field has ``3 L`` values (L = ``env.lookahead_points``): the reference nozzle at
``t + j * lookahead_dt`` (j = 1..L) minus the measured nozzle. The three memory fields are there only
when enabled and need an :class:`ObservationMemory` updated by the environment after each step:
``filtered_error`` (``env.error_filter_s`` > 0): f_k = f_{k-1} + (1 - exp(-dt / error_filter_s))
(e_k - f_{k-1}), f_0 = 0, with e_k the measured world-frame nozzle error after policy step k (with
``env.error_filter_reference = "commanded"`` taken from the reference moved by step k's setpoint
offset, a_pos * residual_position + a_acc * residual_acceleration / kx: where the residual sent
the nozzle; with ``"setpoint"`` by a_pos * residual_position alone, for an acceleration residual
that cancels a force rather than moving the equilibrium); ``previous_action``
(``env.observe_previous_action``): a_{k-1}, 0 at reset; ``disturbance`` (``env.observe_disturbance``):
the mean external force per kg of the last policy step (:mod:`aerial_print_env.sim.force_sensor`), 0 at reset. With
``env.residual_filter_s`` set, a stands for the filtered residual the controller received
(:mod:`aerial_print_env.envs.action_shaping`), in both fields.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numba import njit

from ..config import ConfigError
from ..config.env import EnvConfig
from ..sim.references import BODY, BODY_VEL, EXTRUDING, NOZZLE
from ..sim.world import FleetSim, Measured
from .common import ACTION_ACC, ACTION_DIM, ACTION_POS

#: every field of the observation in order: name, width (``"3L"``: 3 per lookahead point;
#: ``"action"``: ACTION_DIM), meaning, unit, and the setting that enables it (None: always there)
FIELDS: tuple[tuple[str, int | str, str, str, str | None], ...] = (
    ("nozzle_error", 3, "nozzle position error (measured − reference)", "m", None),
    ("body_error", 3, "body position error (measured − reference body origin)", "m", None),
    ("velocity", 3, "body velocity", "m/s", None),
    ("velocity_error", 3, "body velocity error (measured − reference)", "m/s", None),
    ("rotation", 9, "attitude, rotation matrix body → world, row-major", "–", None),
    ("angular_velocity", 3, "angular velocity (body)", "rad/s", None),
    ("arm_angle", 1, "arm joint angle minus its set tilt", "rad", None),
    ("arm_rate", 1, "arm joint rate", "rad/s", None),
    ("lookahead", "3L", "reference nozzle at t + j · lookahead_dt (j = 1..L), relative to the measured nozzle",
     "m", None),
    ("extruding", 1, "extrusion on in the reference", "0/1", None),
    ("material", 1, "material left / tank capacity", "–", None),
    ("filtered_error", 3, "nozzle error low-pass filtered over `error_filter_s` (an estimate of a slow bias"
     " such as the wind); with `env.error_filter_reference: commanded` measured from where the residual sent"
     " the nozzle (`setpoint`: where its setpoint offset alone sent it)", "m", "error_filter_s"),
    ("previous_action", "action", "the previous action (the residual applied, with `env.residual_filter_s`)", "–",
     "observe_previous_action"),
    ("disturbance", 3, "the mean external force (wind, drag, downwash) of the last policy step, over the"
     " vehicle's mass: an accelerometer's, with thrust and mass subtracted (`sim.force_sensor`; exact but in"
     " `noisy`, which adds a bias and white noise)",
     "m/s²", "observe_disturbance"),
)


def _fixed_starts() -> dict[str, int]:
    """Offsets of the fields before the lookahead (they do not depend on the settings)."""
    at, out = 0, {}
    for name, width, *_ in FIELDS:
        if width == "3L":
            out["lookahead"] = at
            return out
        out[name] = at
        at += int(width)
    raise AssertionError("FIELDS has no lookahead field")


_START = _fixed_starts()
# compile-time constants of the kernel, from the declaration above
_O_NOZZLE, _O_BODY, _O_VEL, _O_VEL_ERR = _START["nozzle_error"], _START["body_error"], _START["velocity"], \
    _START["velocity_error"]
_O_ROT, _O_OMEGA, _O_ARM, _O_ARM_RATE = _START["rotation"], _START["angular_velocity"], _START["arm_angle"], \
    _START["arm_rate"]
_O_AHEAD = _START["lookahead"]
#: values of the observation without the lookahead and the memory fields
BASE_WIDTH = _O_AHEAD + 2  # extruding and material follow the lookahead


def _width(width: int | str, cfg: EnvConfig) -> int:
    return 3 * cfg.lookahead_points if width == "3L" else ACTION_DIM if width == "action" else int(width)


def _enabled(setting: str | None, cfg: EnvConfig) -> bool:
    return setting is None or bool(getattr(cfg, setting))


def observation_structure(cfg: EnvConfig) -> dict[str, slice]:
    """The named layout of one agent's observation for these settings: field name -> slice of the
    vector. Kernels, actors, docs and tests use it rather than offsets written by hand (as
    Gymnasium's Ant declares ``observation_structure``)."""
    layout, at = {}, 0
    for name, width, _, _, setting in FIELDS:
        if _enabled(setting, cfg):
            w = _width(width, cfg)
            layout[name] = slice(at, at + w)
            at += w
    return layout


_MEMORY_SETTINGS = tuple(setting for *_, setting in FIELDS if setting is not None)


def needs_memory(cfg: EnvConfig) -> bool:
    """Whether these settings enable a memory field (``memory_dim(cfg) > 0``, at a fraction of its cost)."""
    for setting in _MEMORY_SETTINGS:
        if getattr(cfg, setting):
            return True
    return False


@lru_cache(maxsize=64)
def lookahead_ticks(points: int, lookahead_dt: float, dt: float) -> np.ndarray:
    """The controller ticks ahead of now (points,) at which the lookahead field samples the reference
    (the same array for the same settings: not to be written)."""
    stride = max(1, int(round(lookahead_dt / dt)))
    return np.arange(1, points + 1, dtype=np.int64) * stride


def memory_dim(cfg: EnvConfig) -> int:
    """Number of values of the optional memory fields in the observation (filtered nozzle error,
    previous action, disturbance)."""
    return sum(_width(w, cfg) for _, w, _, _, setting in FIELDS if setting is not None and _enabled(setting, cfg))


def obs_dim(cfg: EnvConfig) -> int:
    """Length of one agent's observation vector for these settings."""
    return BASE_WIDTH + 3 * cfg.lookahead_points + memory_dim(cfg)


def observation_table(cfg: EnvConfig) -> str:
    """The observation's layout for these settings as a Markdown table (index, element, unit)."""
    lines = ["| index | element | unit |", "|---|---|---|"]
    for (name, _, text, unit, setting), (_, sl) in zip(
            [f for f in FIELDS if _enabled(f[4], cfg)], observation_structure(cfg).items()):
        idx = str(sl.start) if sl.stop - sl.start == 1 else f"{sl.start}:{sl.stop}"
        note = "" if setting is None else f" (`env.{setting}`)"
        lines.append(f"| {idx} | `{name}`{note}: {text} | {unit} |")
    return "\n".join(lines)


class ObservationMemory:
    """Per-UAV state behind the optional observation fields: filtered nozzle error, previous action.

    ``dt`` is the policy step, ``kx`` the controller's position gain per kg (an acceleration
    residual a moves the nozzle's equilibrium by a / kx).
    """

    def __init__(self, n: int, cfg: EnvConfig, dt: float, kx: float) -> None:
        self.cfg = cfg
        self.alpha = 1.0 - np.exp(-dt / cfg.error_filter_s) if cfg.error_filter_s > 0 else 0.0
        # the nozzle shift an action of 1 commands, per component (setpoint offset; acceleration / kx)
        self.shift = np.empty(ACTION_DIM)
        self.shift[ACTION_ACC], self.shift[ACTION_POS] = cfg.residual_acceleration / kx, cfg.residual_position
        self.commanded = cfg.error_filter_reference in ("commanded", "setpoint")
        if cfg.error_filter_reference == "setpoint":  # the acceleration residual cancels a force: no shift
            self.shift[ACTION_ACC] = 0.0
        self.error = np.zeros((n, 3))
        self.action = np.zeros((n, ACTION_DIM))
        self.force = np.zeros((n, 3))  # the last step's mean external force per kg, world frame

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Forget the past of all UAVs (or of those where ``mask`` holds): they start on the reference."""
        sel = slice(None) if mask is None else np.asarray(mask, bool)
        self.error[sel] = 0.0
        self.action[sel] = 0.0
        self.force[sel] = 0.0

    def update(self, sim: FleetSim, action: np.ndarray | None) -> None:
        """Fold in the state after one policy step and the action (N, 6) that led to it (None: zero)."""
        self.fold(sim.measured.nozzle if self.alpha > 0 else None,
                  sim.reference_rows()[:, NOZZLE] if self.alpha > 0 else None, action,
                  sim.external_acceleration() if self.cfg.observe_disturbance else None)

    def fold(self, nozzle: np.ndarray | None, reference: np.ndarray | None, action: np.ndarray | None,
             force: np.ndarray | None = None) -> None:
        """:meth:`update` from the measured nozzles (N, 3) and their reference nozzles (N, 3) (both
        unused, may be None, without the error filter) and the last step's mean external force per kg
        (N, 3; needed with ``env.observe_disturbance``): the batched vector env folds all its lanes
        in at once."""
        if self.cfg.observe_disturbance:
            if force is None:
                raise ValueError("env.observe_disturbance needs the last step's mean external force per kg")
            self.force[:] = force
        if self.alpha > 0:
            e = nozzle - reference
            if self.commanded and action is not None:
                shift = action * self.shift
                e = e - shift[:, ACTION_ACC] - shift[:, ACTION_POS]
            self.error += self.alpha * (e - self.error)
        self.action[:] = 0.0 if action is None else action

    def features(self, rt: np.ndarray, uavs: np.ndarray) -> np.ndarray:
        """The memory fields (len(uavs), memory_dim) with ``rt`` the (len(uavs), 3, 3) world -> body rotations."""
        parts = []
        if self.alpha > 0:
            parts.append(np.einsum("nij,nj->ni", rt, self.error[uavs]))
        if self.cfg.observe_previous_action:
            parts.append(self.action[uavs])
        if self.cfg.observe_disturbance:
            parts.append(np.einsum("nij,nj->ni", rt, self.force[uavs]))
        return np.concatenate(parts, axis=1) if parts else np.zeros((len(uavs), 0))


def observations(sim: FleetSim, cfg: EnvConfig, uavs: np.ndarray | slice,
                 memory: ObservationMemory | None = None) -> np.ndarray:
    """Observations (len(uavs), obs_dim) float32 of the given UAVs (indices, or a slice such as
    ``slice(None)``: every UAV), laid out as :data:`FIELDS`."""
    if memory is None and needs_memory(cfg):
        raise ConfigError(f"env.error_filter_s={cfg.error_filter_s!r} / env.observe_previous_action="
                          f"{cfg.observe_previous_action!r} need an ObservationMemory, which this environment"
                          " does not keep (supported by AerialPrint-v0)")
    L = cfg.lookahead_points
    ahead = sim.reference_nozzle(lookahead_ticks(L, cfg.lookahead_dt, sim.dt)) if L else np.zeros((sim.n, 0, 3))
    return observations_of(sim.measured, sim.reference_rows(), ahead, float(sim.config.fleet.arm.tilt), sim.material,
                           sim.capacity, cfg, uavs, memory)


def observations_of(meas: Measured, rows: np.ndarray, ahead: np.ndarray, tilt: float, material: np.ndarray,
                    capacity: np.ndarray, cfg: EnvConfig, uavs: np.ndarray | slice,
                    memory: ObservationMemory | None = None) -> np.ndarray:
    """:func:`observations` from the measured state, reference rows (N, width), lookahead nozzles
    (N, L, 3), tank material and capacity (N,) of N UAVs (the batched vector env passes all its
    lanes' at once): the whole block in one compiled call, then the asked-for rows."""
    out = np.empty((len(rows), BASE_WIDTH + 3 * ahead.shape[1]))
    observation_block(meas.nozzle, meas.position, meas.velocity, meas.rotation, meas.angular_velocity,
                      meas.arm_angle, meas.arm_rate, rows, NOZZLE.start, BODY.start, BODY_VEL.start, EXTRUDING,
                      ahead, tilt, material, capacity, out)
    out = out[uavs]
    if memory is not None and needs_memory(cfg):
        out = np.concatenate([out, memory.features(np.swapaxes(meas.rotation[uavs], 1, 2), uavs)], axis=1)
    return out.astype(np.float32)


@njit("void(float64[:, :], float64[:, :], float64[:, :], float64[:, :, :], float64[:, :], float64[:], float64[:],"
      " float64[:, :], int64, int64, int64, int64, float64[:, :, :], float64, float64[:], float64[:], float64[:, :])",
      cache=True, nogil=True)
def observation_block(nozzle, pos, vel, rot, omega, arm_angle, arm_rate, rows, c_nozzle, c_body, c_body_vel,  # noqa: ANN001, ANN201
                      c_extruding, ahead, tilt, material, capacity, out):  # noqa: ANN001
    """Every UAV's observation without the memory fields (float64) into ``out`` (N, BASE_WIDTH + 3 L):
    world-frame differences rotated into the body frame (R^T v); ``c_*`` are reference-row columns."""
    n, L = pos.shape[0], ahead.shape[1]
    w = np.empty((4 + L, 3))
    at = np.empty(4 + L, np.int64)  # where each rotated vector goes
    at[0], at[1], at[2], at[3] = _O_NOZZLE, _O_BODY, _O_VEL, _O_VEL_ERR
    for m in range(L):
        at[4 + m] = _O_AHEAD + 3 * m
    for i in range(n):
        for j in range(3):
            w[0, j] = nozzle[i, j] - rows[i, c_nozzle + j]
            w[1, j] = pos[i, j] - rows[i, c_body + j]
            w[2, j] = vel[i, j]
            w[3, j] = vel[i, j] - rows[i, c_body_vel + j]
            for m in range(L):
                w[4 + m, j] = ahead[i, m, j] - nozzle[i, j]
        o = out[i]
        for k in range(4 + L):
            for j in range(3):
                o[at[k] + j] = (rot[i, 0, j] * w[k, 0] + rot[i, 1, j] * w[k, 1]) + rot[i, 2, j] * w[k, 2]
        for j in range(3):
            for k in range(3):
                o[_O_ROT + 3 * j + k] = rot[i, j, k]
            o[_O_OMEGA + j] = omega[i, j]
        o[_O_ARM] = arm_angle[i] - tilt
        o[_O_ARM_RATE] = arm_rate[i]
        o[_O_AHEAD + 3 * L] = 1.0 if rows[i, c_extruding] > 0.5 else 0.0
        o[_O_AHEAD + 3 * L + 1] = material[i] / capacity[i]
