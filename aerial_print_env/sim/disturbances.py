"""Disturbances acting on the fleet: wind drag with seeded gusts, and sensor noise.

Everything is vectorised over the N UAVs and draws from one ``numpy.random.Generator`` handed
in by the simulator, so that an episode is reproduced exactly by its seed. (Motor lag is not
here: the scenario's time constant goes into the MJCF, where each rotor actuator becomes a
first-order filter that MuJoCo integrates at the physics rate.)
"""

from __future__ import annotations

import math

import numpy as np

from numba import njit

from ..config.scenario import NoiseConfig, WindConfig

#: columns of the measured state block written by :func:`noisy_state` (one row per UAV)
M_POS, M_VEL, M_ROT, M_OMEGA, M_ARM, M_NOZZLE = slice(0, 3), slice(3, 6), slice(6, 15), slice(15, 18), 18, slice(19, 22)
M_ARM_RATE = 22
MEASURED_WIDTH = 23
#: columns of a tick's scaled noise draw (N, NOISE_WIDTH) of :class:`SensorNoise`
Z_POS, Z_VEL, Z_ATT, Z_OMEGA, Z_ARM, Z_ARM_RATE = slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12), 12, 13
NOISE_WIDTH = 14


@njit("void(float64[:, :], float64[:, :], float64, float64[:, :])", cache=True, nogil=True)
def quadratic_drag(wind, vel, k, out):  # noqa: ANN001, ANN201
    """Drag k |w - v| (w - v) on each UAV into ``out`` (N, 3); ``wind`` is (N, 3) or (1, 3) (shared)."""
    shared = wind.shape[0] == 1
    for i in range(vel.shape[0]):
        w = 0 if shared else i
        r0, r1, r2 = wind[w, 0] - vel[i, 0], wind[w, 1] - vel[i, 1], wind[w, 2] - vel[i, 2]
        s = k * math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        out[i, 0], out[i, 1], out[i, 2] = s * r0, s * r1, s * r2


@njit("void(float64[:, :], float64[:, :], float64[:, :, :], float64[:, :], float64[:], float64[:], float64[:, :],"
      " float64, float64, float64[:, :])", cache=True, nogil=True)
def noisy_state(pos, vel, rot, omega, arm, arm_rate, z, l_ex, l_g, out):  # noqa: ANN001, ANN201
    """The measured state from the true one and the scaled noise ``z`` (N, NOISE_WIDTH): position
    + z[0:3], velocity + z[3:6], R dR with dR the rotation of the vector z[6:9] (Rodrigues), body
    rates + z[9:12], arm angle + z[12], arm rate + z[13], and the nozzle those give
    (p + R r(theta)); into ``out`` (N, MEASURED_WIDTH), columns ``M_*``."""
    for i in range(pos.shape[0]):
        for j in range(3):
            out[i, j] = pos[i, j] + z[i, j]
            out[i, 3 + j] = vel[i, j] + z[i, 3 + j]
            out[i, 15 + j] = omega[i, j] + z[i, 9 + j]
        vx, vy, vz = z[i, 6], z[i, 7], z[i, 8]
        theta = math.sqrt(vx * vx + vy * vy + vz * vz)
        d = np.eye(3)
        if theta > 1e-12:
            kx, ky, kz = vx / theta, vy / theta, vz / theta
            s, c = math.sin(theta), 1.0 - math.cos(theta)
            k = np.array([[0.0, -kz, ky], [kz, 0.0, -kx], [-ky, kx, 0.0]])
            d = d + s * k + c * (k @ k)
        for r in range(3):
            for col in range(3):
                out[i, 6 + 3 * r + col] = rot[i, r, 0] * d[0, col] + rot[i, r, 1] * d[1, col] + rot[i, r, 2] * d[2, col]
        a = arm[i] + z[i, 12]
        out[i, 18] = a
        ax, az = -l_g * math.sin(a), -l_ex - l_g * math.cos(a)
        for r in range(3):
            out[i, 19 + r] = out[i, r] + out[i, 6 + 3 * r] * ax + out[i, 6 + 3 * r + 2] * az
        out[i, 22] = arm_rate[i] + z[i, 13]



@njit("void(float64[:], float64[:, :], float64[:, :], float64, float64, float64, float64, float64[:], float64[:],"
      " float64[:, :])", cache=True, nogil=True)
def gust_step(shared, own, z, a, b, c_shared, c_own, mean, std, out):  # noqa: ANN001, ANN201
    """One exact OU step of the shared (3,) and own (N, 3) gust states with the normals ``z``
    (N+1, 3), in place, and the gusty wind mean + (c_shared shared + c_own own) std into ``out``
    (N, 3): the same arithmetic as the numpy formulation, in one compiled call per tick."""
    for j in range(3):
        shared[j] = a * shared[j] + b * z[0, j]
    for i in range(own.shape[0]):
        for j in range(3):
            own[i, j] = a * own[i, j] + b * z[i + 1, j]
            out[i, j] = mean[j] + (c_shared * shared[j] + c_own * own[i, j]) * std[j]

#: standard normals are drawn for this many values at once (ticks x UAVs x components), so that a
#: tick costs no generator call; the draws, and so an episode, still follow from the seed alone
_DRAW_BLOCK = 8192


def _block_ticks(width: int) -> int:
    """How many ticks of ``width`` normals one draw holds (at least one)."""
    return max(1, _DRAW_BLOCK // max(width, 1))


def episode_mean(cfg: WindConfig, rng: np.random.Generator) -> np.ndarray:
    """The mean wind of one episode (3,): the configured one, turned and scaled as configured.

    Nothing is drawn unless ``random_heading`` or a ``mean_scale`` range is set, so the gusts of
    a fixed-wind episode do not depend on these options.
    """
    mean = np.asarray(cfg.mean, dtype=float).copy()
    lo, hi = cfg.mean_scale
    if cfg.random_heading:
        heading = rng.uniform(0.0, 2.0 * np.pi)
        c, s = np.cos(heading), np.sin(heading)
        mean[:2] = c * mean[0] - s * mean[1], s * mean[0] + c * mean[1]
    return mean * (rng.uniform(lo, hi) if lo != hi else lo)


class Wind:
    """Steady wind plus first-order Gauss-Markov gusts per UAV; gives the drag force on each body."""

    def __init__(self, cfg: WindConfig, n: int, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self.n = n
        self.rng = rng
        self.mean = episode_mean(cfg, rng)
        self._mean_row = self.mean.reshape(1, 3).copy()
        self._k_drag = 0.5 * cfg.air_density * cfg.drag_area
        self.std = np.asarray(cfg.gust_std, dtype=float)
        self.enabled_gusts = cfg.gust_model != "none" and bool(np.any(self.std > 0))
        self.shared = np.zeros(3)
        self.own = np.zeros((n, 3))
        self._draws = np.empty((0, n + 1, 3))
        self._next = 0
        self._velocity: np.ndarray | None = None
        self._ab: tuple[float, float, float] | None = None
        if self.enabled_gusts:
            self.shared = rng.standard_normal(3)
            self.own = np.ascontiguousarray(rng.standard_normal((n, 3)))

    @property
    def time_constant(self) -> float:
        """Correlation time of the gusts, s (Dryden: L / V with V at least 1 m/s)."""
        if self.cfg.gust_model == "dryden":
            return self.cfg.gust_length_scale / max(float(np.linalg.norm(self.mean)), 1.0)
        return self.cfg.gust_time_constant

    def step(self, dt: float) -> None:
        """Advance the gust processes by ``dt`` seconds (exact discretisation of the OU process)."""
        if not self.enabled_gusts:
            return
        a, b = self.discretisation(dt)
        z = self._normals()
        c = self.cfg.gust_shared
        self._velocity = np.empty((self.n, 3))  # fresh: a caller may keep the previous tick's field
        gust_step(self.shared, self.own, z, a, b, math.sqrt(c), math.sqrt(1.0 - c), self.mean, self.std,
                  self._velocity)

    def discretisation(self, dt: float) -> tuple[float, float]:
        """The OU step's factors (a, b) for a step of ``dt`` s (they depend only on dt and the mean wind)."""
        if self._ab is None or self._ab[0] != dt:
            a = math.exp(-dt / self.time_constant)
            self._ab = (dt, a, math.sqrt(1.0 - a * a))
        return self._ab[1], self._ab[2]

    def _normals(self) -> np.ndarray:
        """The next step's standard normals (N+1, 3), from the block drawn ahead."""
        if self._next >= len(self._draws):
            self._draws = self.rng.standard_normal((_block_ticks(3 * (self.n + 1)), self.n + 1, 3))
            self._next = 0
        z = self._draws[self._next]
        self._next += 1
        return z

    def normals(self, k: int) -> np.ndarray:
        """The standard normals (k, N+1, 3) of the next ``k`` :meth:`step` calls, taken as they would
        take them (the batched world steps many one-UAV winds' gusts in one compiled call)."""
        if self._next + k <= len(self._draws):  # no new block within them
            self._next += k
            return self._draws[self._next - k:self._next]
        out = np.empty((k, self.n + 1, 3))
        for t in range(k):
            out[t] = self._normals()
        return out

    def velocity(self) -> np.ndarray:
        """Wind velocity at each UAV, (N, 3) m/s: mean plus unit-variance gusts scaled by gust_std."""
        if not self.enabled_gusts:
            return np.broadcast_to(self.mean, (self.n, 3)).copy()
        return self._gusty().copy()

    def _gusty(self) -> np.ndarray:
        """The gusty wind (N, 3), computed once per :meth:`step`."""
        if self._velocity is None:
            c = self.cfg.gust_shared
            gust = math.sqrt(c) * self.shared[None, :] + math.sqrt(1.0 - c) * self.own
            self._velocity = self.mean[None, :] + gust * self.std[None, :]
        return self._velocity

    def field(self) -> np.ndarray:
        """Wind velocity rows for :func:`quadratic_drag`: (N, 3) with
        gusts, else the mean wind as one shared row (1, 3)."""
        return self._gusty() if self.enabled_gusts else self._mean_row

    def force(self, body_velocity: np.ndarray) -> np.ndarray:
        """Quadratic drag 0.5 rho CdA |w - v| (w - v) on each UAV, (N, 3) N."""
        wind = self.field()
        out = np.empty((self.n, 3))
        quadratic_drag(wind, np.asarray(body_velocity, dtype=np.float64), self._k_drag, out)
        return out


def small_rotations(rotvec: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of rotation vectors (N, 3) by Rodrigues' formula."""
    theta = np.linalg.norm(rotvec, axis=1)
    safe = np.where(theta > 1e-12, theta, 1.0)
    k = rotvec / safe[:, None]
    kx = np.zeros((len(rotvec), 3, 3))
    kx[:, 0, 1], kx[:, 0, 2] = -k[:, 2], k[:, 1]
    kx[:, 1, 0], kx[:, 1, 2] = k[:, 2], -k[:, 0]
    kx[:, 2, 0], kx[:, 2, 1] = -k[:, 1], k[:, 0]
    s = np.sin(theta)[:, None, None]
    c = (1.0 - np.cos(theta))[:, None, None]
    return np.eye(3)[None] + s * kx + c * (kx @ kx)


class SensorNoise:
    """White Gaussian noise on measured position, velocity, attitude, body rates and arm angle."""

    def __init__(self, cfg: NoiseConfig, n: int, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self.n = n
        self.rng = rng
        self.enabled = any(
            v > 0 for v in (cfg.position_std, cfg.velocity_std, cfg.attitude_std,
                            cfg.angular_velocity_std, cfg.arm_angle_std, cfg.arm_rate_std)
        )
        self.std = np.r_[np.repeat([cfg.position_std, cfg.velocity_std, cfg.attitude_std,
                                    cfg.angular_velocity_std], 3), cfg.arm_angle_std, cfg.arm_rate_std]
        self._draws = np.empty((0, n, NOISE_WIDTH))
        self._next = 0

    def draw(self) -> np.ndarray:
        """The next tick's noise (N, NOISE_WIDTH), scaled: position, velocity, attitude (rotation
        vector), body rates, arm angle, arm rate (columns ``Z_*``)."""
        return self._normals() * self.std

    def _normals(self) -> np.ndarray:
        """The next tick's unscaled normals (N, NOISE_WIDTH), from the block drawn ahead."""
        if self._next >= len(self._draws):
            self._draws = self.rng.standard_normal((_block_ticks(NOISE_WIDTH * self.n), self.n, NOISE_WIDTH))
            self._next = 0
        self._next += 1
        return self._draws[self._next - 1]

    def normals(self, k: int) -> np.ndarray:
        """The unscaled normals (k, N, NOISE_WIDTH) of the next ``k`` :meth:`draw` calls (each is these
        times ``std``), taken as they would take them (the batched world draws many lanes' at once)."""
        if self._next + k <= len(self._draws):
            self._next += k
            return self._draws[self._next - k:self._next]
        out = np.empty((k, self.n, NOISE_WIDTH))
        for t in range(k):
            out[t] = self._normals()
        return out

    def measure(self, pos: np.ndarray, vel: np.ndarray, rot: np.ndarray, omega: np.ndarray, arm: np.ndarray,
                arm_rate: np.ndarray, length_to_joint: float, length_to_nozzle: float) -> np.ndarray:
        """The noisy state and the nozzle it implies, packed (N, MEASURED_WIDTH) as
        :func:`noisy_state` writes it (one compiled call)."""
        out = np.empty((self.n, MEASURED_WIDTH))
        noisy_state(pos, vel, rot, omega, np.ascontiguousarray(arm, dtype=np.float64),
                    np.ascontiguousarray(arm_rate, dtype=np.float64), self.draw(),
                    float(length_to_joint), float(length_to_nozzle), out)
        return out

    def apply(
        self, pos: np.ndarray, vel: np.ndarray, rot: np.ndarray, omega: np.ndarray, arm: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Noisy copies of (pos (N,3), vel (N,3), rot (N,3,3), omega (N,3), arm (N,)); exact when disabled."""
        if not self.enabled:
            return pos, vel, rot, omega, arm
        z = self.draw()
        return (pos + z[:, Z_POS], vel + z[:, Z_VEL], rot @ small_rotations(z[:, Z_ATT]), omega + z[:, Z_OMEGA],
                arm + z[:, Z_ARM])
