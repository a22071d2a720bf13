"""The force sensor: the mean external force of the last policy step on each UAV, per kg.

What an accelerometer on the vehicle gives, averaged over the step's controller ticks, with the
rotors' thrust and the vehicle's mass subtracted: the wind's and the drag's loads on the body and on
the arm body (and the other UAVs' downwash), as MuJoCo's ``xfrc_applied`` holds them at each tick
(:class:`StepForce` sums them), over the whole vehicle's mass (body, tank with the material left,
arm). :func:`step_acceleration` is the exact value; :class:`ForceSensorError` adds what a real sensor
and thrust model get wrong (the scenario's ``noise.acceleration_std`` per tick and
``noise.acceleration_bias_std``; both 0, and the reading exact, outside ``noisy``). The observation's
``disturbance`` field (``env.observe_disturbance``) shows it in the body frame; 0 before the first
step of an episode.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..config.scenario import NoiseConfig


def vehicle_masses(model: mujoco.MjModel, body: np.ndarray) -> np.ndarray:
    """Each UAV's whole mass (N,) kg: its tree's, from the root of its body ``body`` (N,)."""
    return np.asarray(model.body_subtreemass[model.body_rootid[np.asarray(body, np.int64)]], float)


class StepForce:
    """The external force on each UAV's body plus arm body, summed over the ticks of the current
    policy step (the simulator calls :meth:`start` before a step's first tick and :meth:`add` after
    each ``mj_step``; a lane of the batched world is a row)."""

    def __init__(self, n: int) -> None:
        self.sum = np.zeros((n, 3))
        self.ticks = np.zeros(n, dtype=np.int64)
        self.last = np.zeros((n, 3))  # the latest tick's force (N, 3), N, world frame; 0 before the first tick

    def start(self) -> None:
        """A new step: nothing summed yet."""
        self.sum[:] = 0.0
        self.ticks[:] = 0

    def add(self, data: mujoco.MjData, body: np.ndarray, arm_body: np.ndarray) -> None:
        """Add the tick's loads (``data.xfrc_applied`` of ``body`` and ``arm_body``, (N,) each)."""
        x = data.xfrc_applied
        self.last = x[body, :3] + x[arm_body, :3]
        self.sum += self.last
        self.ticks += 1


def step_acceleration(model: mujoco.MjModel, body: np.ndarray, force: StepForce) -> np.ndarray:
    """The mean external force of the step ``force`` summed on each UAV, over its mass (N, 3), m/s^2,
    world frame; 0 for a UAV with no tick summed yet."""
    ticks = np.maximum(force.ticks, 1)[:, None]
    return np.where(force.ticks[:, None] > 0, force.sum / ticks, 0.0) / vehicle_masses(model, body)[:, None]


class ForceSensorError:
    """A real force sensor's error on :func:`step_acceleration`: a constant bias per UAV and episode
    in the body frame (accelerometer bias and the thrust model's error left after calibration) plus
    white noise of ``acceleration_std`` per tick, so ``acceleration_std / sqrt(ticks)`` on a step's
    mean, drawn from its own generator so that no other draw of the episode moves. Readings are
    cached per ``key`` (the tick): asking twice in a tick reads the same value."""

    def __init__(self, cfg: NoiseConfig, n: int, rng: np.random.Generator) -> None:
        self.std = float(cfg.acceleration_std)
        self.enabled = self.std > 0 or cfg.acceleration_bias_std > 0
        self.rng = rng
        self.bias = rng.standard_normal((n, 3)) * cfg.acceleration_bias_std if self.enabled else np.zeros((n, 3))
        self._key: object = None
        self._reading = np.zeros((n, 3))
        self._tick_white: np.ndarray | None = None  # with per-tick readings: the step's mean white noise
        self._tick_key: object = None  # the reading (read's key) that mean belongs to

    def tick_noise(self, k: int, key: object) -> np.ndarray:
        """The white noise (k, N, 3), m/s^2, body frame, of the per-tick readings of the next step's ``k``
        ticks (:func:`tick_reading`), drawn at once; the step's reading, asked with ``key`` (the key
        :meth:`read` gets after that step), then takes their mean as its white part, so both sensors
        see one noise (zeros, nothing drawn, when disabled)."""
        n = self.bias.shape[0]
        if not self.enabled:
            return np.zeros((k, n, 3))
        z = self.rng.standard_normal((k, n, 3)) * self.std
        self._tick_white, self._tick_key = z.mean(axis=0), key
        return z

    def read(self, exact: np.ndarray, rotation: np.ndarray, ticks: np.ndarray, key: object) -> np.ndarray:
        """The reading (N, 3), m/s^2, world frame, of the exact step mean ``exact`` (N, 3) over ``ticks``
        (N,) ticks on UAVs whose body rotations are ``rotation`` (N, 3, 3); the exact value itself when
        disabled, and 0 where no tick was summed (no reading yet)."""
        if not self.enabled:
            return exact
        if not np.any(np.asarray(ticks) > 0):  # no reading yet: nothing drawn, so a peek moves no later reading
            return np.zeros_like(exact)
        if key != self._key:
            self._key = key
            t = np.asarray(ticks)
            if self._tick_white is not None and key == self._tick_key:  # the mean of this step's tick noise
                white, self._tick_white = self._tick_white, None
            else:
                white = self.rng.standard_normal(exact.shape) * (self.std / np.sqrt(np.maximum(t, 1)))[:, None]
            self._reading = np.where(t[:, None] > 0, np.einsum("nij,nj->ni", rotation, self.bias + white), 0.0)
        return exact + self._reading


def reading_key(episode: int, tick: int) -> tuple[int, int]:
    """The key of a step's reading (:meth:`ForceSensorError.read`, :meth:`ForceSensorError.tick_noise`):
    the episode and the tick after the step, so that asking twice in a tick reads the same value."""
    return int(episode), int(tick)


def tick_reading(last: np.ndarray, mass: np.ndarray, rotation: np.ndarray, bias: np.ndarray, on: np.ndarray,
                 white: np.ndarray) -> np.ndarray:
    """One tick's reading of the force sensor (N, 3), m/s^2, world frame: the tick's external force
    ``last`` (N, 3) over the vehicles' ``mass`` (N,), plus, where the sensor's error is ``on`` (N,),
    its ``bias`` and this tick's ``white`` noise (N, 3 each, body frame;
    :meth:`ForceSensorError.tick_noise`) turned by the body ``rotation`` (N, 3, 3). What the per-tick
    force feed-forward (``env.residual_base: force_observer_tick``) acts on one tick later."""
    out = last / mass[:, None]
    if on.any():
        out[on] += np.einsum("nij,nj->ni", rotation[on], bias[on] + white[on])
    return out


def fed_forward(base_acc: np.ndarray, reading: np.ndarray, bound: float) -> np.ndarray:
    """The acceleration residual (N, 3) of a tick with the force fed forward: ``base_acc`` plus minus
    the last tick's ``reading``, each within ``bound`` (m/s^2)."""
    return np.clip(base_acc + np.clip(-reading, -bound, bound), -bound, bound)
