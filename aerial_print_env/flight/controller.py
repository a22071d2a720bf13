"""Geometric tracking control on SE(3) (Lee, Leok & McClamroch, CDC 2010), vectorised over a fleet.

API (stable; the fleet simulator builds on it)::

    ctrl = SE3Controller(params: VehicleParams, cfg: FlightConfig, on_invalid="raise")
    thrusts, info = ctrl.compute(state: FleetState, ref: FlatReference)   # thrusts (N, 4), N
    ctrl.reset(mask=None)           # clear the integral term (all UAVs or a boolean mask)
    ctrl.set_mass(mass, inertia=None)   # the tanks empty as they print

The law, per UAV, world z up (Lee's paper has e3 down; signs adapted), gains per unit mass/inertia::

    e_x = x - x_d,  e_v = v - v_d,  e_i = integral of e_x (optional, ki > 0, anti-windup)
    F   = m (-kx e_x - kv e_v - ki e_i + g e3 + a_d)           desired force, world
    f   = F . R e3                                              collective thrust
    b3d = F / |F|,  b1c = (cos psi, sin psi, 0),  b2d = unit(b3d x b1c),  b1d = b2d x b3d
    R_d = [b1d b2d b3d]
    hat(Omega_d) = R_d^T dR_d,   hat(dOmega_d) = R_d^T ddR_d - hat(Omega_d)^2
    e_R = 1/2 vee(R_d^T R - R^T R_d),   e_Omega = Omega - R^T R_d Omega_d
    M   = -kR J e_R - kOmega J e_Omega + Omega x J Omega
          - J (hat(Omega) R^T R_d Omega_d - R^T R_d dOmega_d)  [+ m g c x R^T e3]

Omega_d and dOmega_d come from differential flatness of the reference: the same construction
applied to the feed-forward force F_ff = m (a_d + g e3), differentiated exactly with dF = m j_d,
ddF = m s_d and the yaw rate and acceleration (:func:`flat_feedforward`; the feedback terms are
not differentiated). A reference may carry them precomputed for a whole trajectory (one
vectorised call), which keeps the per-step cost low; R_d itself always uses the full F. The bracketed last
term cancels the gravity torque of a known centre-of-mass offset ``c`` (the hanging arm); it is
zero when ``params.com`` is zero (pure Lee 2010).

The wrench is allocated to the rotors as :class:`~aerial_print_env.flight.allocation.Allocator`
does (thrust kept first, then roll/pitch, then yaw). ``compute`` runs the law and the allocation
for the whole fleet in one compiled call (:mod:`aerial_print_env.flight.kernel`, ~3 us; the
numpy functions below serve the trajectory-wide feed-forward and the tests). A non-finite value
anywhere in the state or the reference makes F or M non-finite; the kernel detects that per UAV,
and ``compute`` names the UAV and the field and raises :class:`ControlInputError`
(``on_invalid="raise"``) or, with ``"flag"``, commands zero thrust to those UAVs and reports
them in ``info.invalid``; NaN never reaches the rotors.
"""

from __future__ import annotations

import numpy as np

from ..config.flight import FlightConfig
from . import kernel as K
from .allocation import Allocator
from .params import GRAVITY, VehicleParams
from .state import FlatReference, FleetState

_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0
_GE3 = np.array([0.0, 0.0, GRAVITY])


def _shapes(n: int) -> tuple:
    """Shapes of the kernel's state and reference arguments for ``n`` UAVs."""
    v = (n, 3)
    return (v, v, (n, 3, 3), v, v, v, v, (n,), v, v)


class ControlInputError(ValueError):
    """The controller got a non-finite state or reference value."""


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Batched cross product over the last axis, written out (np.cross is slow on small arrays, an
    einsum over the Levi-Civita tensor three times slower on long ones; all three agree bit for bit)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def hat(v: np.ndarray) -> np.ndarray:
    """Skew matrices (..., 3, 3) with hat(a) b = a x b."""
    return np.einsum("ijk,...j->...ik", _EPS, v)


def vee(m: np.ndarray) -> np.ndarray:
    """Inverse of :func:`hat` on the skew part: (m21, m02, m10)."""
    return np.stack((m[..., 2, 1], m[..., 0, 2], m[..., 1, 0]), axis=-1)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)[..., None]


def unit_derivatives(v: np.ndarray, dv: np.ndarray, ddv: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """u = v/|v| and its first two time derivatives, given those of v (all (..., 3))."""
    n2 = _dot(v, v)
    n = np.sqrt(n2)
    vdv = _dot(v, dv)
    u = v / n
    du = dv / n - v * vdv / (n * n2)
    ddu = (ddv / n - 2.0 * dv * vdv / (n * n2) - v * (_dot(dv, dv) + _dot(v, ddv)) / (n * n2)
           + 3.0 * v * vdv * vdv / (n * n2 * n2))
    return u, du, ddu


def desired_attitude(force: np.ndarray, dforce: np.ndarray, ddforce: np.ndarray, yaw: np.ndarray,
                     yaw_rate: np.ndarray, yaw_acc: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """R_d (N, 3, 3) from the desired force and yaw, with Omega_d and dOmega_d (N, 3), body frame."""
    b3, db3, ddb3 = unit_derivatives(force, dforce, ddforce)
    c, s = np.cos(yaw), np.sin(yaw)
    zero = np.zeros_like(yaw)
    b1c = np.stack((c, s, zero), -1)
    perp = np.stack((-s, c, zero), -1)
    db1c = perp * yaw_rate[:, None]
    ddb1c = perp * yaw_acc[:, None] - b1c * (yaw_rate * yaw_rate)[:, None]
    x = cross(np.stack((b3, db3, b3, ddb3, db3, b3)), np.stack((b1c, b1c, db1c, b1c, db1c, ddb1c)))
    b2, db2, ddb2 = unit_derivatives(x[0], x[1] + x[2], x[3] + 2.0 * x[4] + x[5])
    y = cross(np.stack((b2, db2, b2, ddb2, db2, b2)), np.stack((b3, b3, db3, b3, db3, ddb3)))
    cols = np.stack((y[0], b2, b3, y[1] + y[2], db2, db3, y[3] + 2.0 * y[4] + y[5], ddb2, ddb3), -1)
    rd, drd, ddrd = cols[..., 0:3], cols[..., 3:6], cols[..., 6:9]
    w = np.swapaxes(rd, -1, -2) @ np.concatenate((drd, ddrd), -1)
    omega_hat = w[..., 0:3]
    omega = vee(omega_hat)
    domega = vee(w[..., 3:6] - omega_hat @ omega_hat)
    return rd, omega, domega


def flat_feedforward(ref: FlatReference) -> tuple[np.ndarray, np.ndarray]:
    """Omega_d and dOmega_d (N, 3) from the reference's acceleration, jerk, snap and yaw
    derivatives (differential flatness; the mass cancels in the thrust direction). Vectorised over
    any leading size, so a whole trajectory's feed-forward is one call."""
    _, omega, domega = desired_attitude(ref.acceleration + _GE3, ref.jerk, ref.snap, ref.yaw,
                                        ref.yaw_rate, ref.yaw_acceleration)
    return omega, domega


class ControlInfo:
    """What one controller call computed, per UAV (leading axis N): read-only views of the
    kernel's packed output, made on access."""

    __slots__ = ("_out", "Omega_d")

    def __init__(self, out: np.ndarray, omega_d: np.ndarray) -> None:
        self._out = out
        self.Omega_d = omega_d  # (N, 3) flatness feed-forward angular velocity, frame of R_d

    @property
    def thrust(self) -> np.ndarray:
        """(N,) collective thrust f, N."""
        return self._out[:, K.O_F]

    @property
    def moment(self) -> np.ndarray:
        """(N, 3) body moment, N m."""
        return self._out[:, K.O_M]

    @property
    def e_x(self) -> np.ndarray:
        return self._out[:, K.O_EX]

    @property
    def e_v(self) -> np.ndarray:
        return self._out[:, K.O_EV]

    @property
    def e_R(self) -> np.ndarray:
        return self._out[:, K.O_ER]

    @property
    def e_Omega(self) -> np.ndarray:
        return self._out[:, K.O_EW]

    @property
    def R_d(self) -> np.ndarray:
        """(N, 3, 3) desired attitude."""
        return self._out[:, K.O_RD].reshape(-1, 3, 3)

    @property
    def saturated(self) -> np.ndarray:
        """(N,) bool: the allocation clipped or scaled the wrench."""
        return self._out[:, K.O_SAT] > 0.5

    @property
    def invalid(self) -> np.ndarray:
        """(N,) bool: non-finite input, rotors commanded to zero."""
        return self._out[:, K.O_BAD] > 0.5


class SE3Controller:
    """Lee-Leok-McClamroch SE(3) tracking controller for N UAVs at once (see module docstring)."""

    def __init__(self, params: VehicleParams, cfg: FlightConfig | None = None,
                 on_invalid: str = "raise", dt: float | None = None) -> None:
        cfg = cfg or FlightConfig()
        if on_invalid not in ("raise", "flag"):
            raise ValueError(f"on_invalid must be 'raise' or 'flag', got {on_invalid!r}")
        self.cfg = cfg
        self.on_invalid = on_invalid
        self.dt = 1.0 / cfg.controller_rate_hz if dt is None else float(dt)
        self.n = params.n
        self.allocator = Allocator(params.rotor_arm, params.torque_coefficient, params.max_thrust, self.n)
        self.integral = np.zeros((self.n, 3))
        self._last_saturated = np.zeros(self.n, bool)
        self._gains = np.zeros(K.GAINS_WIDTH)
        self._gains[[K.G_KX, K.G_KV, K.G_KR, K.G_KOMEGA, K.G_KI, K.G_ILIM, K.G_GRAVITY]] = (
            cfg.kx, cfg.kv, cfg.kR, cfg.kOmega, cfg.ki, cfg.integral_limit, GRAVITY)
        self._gains[K.G_DT] = self.dt
        self.set_params(params)

    def set_params(self, params: VehicleParams) -> None:
        """Adopt new masses, inertias and centre-of-mass offsets (same fleet size)."""
        if params.n != self.n:
            raise ValueError(f"params describe {params.n} UAVs, the controller {self.n}")
        self.params = params
        mgc = params.com * (params.mass * GRAVITY)[:, None]
        self._packed = K.pack_params(params.mass, params.inertia, mgc, self.allocator.A_inv,
                                     self.allocator.max_thrust)

    def set_mass(self, mass: np.ndarray, inertia: np.ndarray | None = None) -> None:
        """Update the masses (and inertias) as material is used."""
        self.set_params(self.params.with_mass(mass, inertia))

    def set_arm_moment(self, mgc: np.ndarray) -> None:
        """Set the centre-of-mass moment term m g c (N, 3), body frame, of every UAV: an actuated
        arm moves its mass with the joint (:func:`aerial_print_env.flight.arm.arm_gravity_moment`).
        Holds until the next :meth:`set_params`/:meth:`set_mass`, which restore the configured tilt's."""
        self._packed[:, K.P_MGC] = mgc

    def kernel_arguments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The packed parameters, the gains and the (mutable) integral and saturation state, as
        :func:`aerial_print_env.flight.kernel.lee_fleet` takes them: for compiled callers that fuse
        the law into a larger per-tick kernel (the fleet simulator)."""
        return self._packed, self._gains, self.integral, self._last_saturated

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Clear the integral state of all UAVs, or of those where ``mask`` holds."""
        if mask is None:
            self.integral[:] = 0.0
            self._last_saturated[:] = False
        else:
            self.integral[mask] = 0.0
            self._last_saturated[mask] = False

    def compute(self, state: FleetState, ref: FlatReference) -> tuple[np.ndarray, ControlInfo]:
        """Rotor thrusts (N, 4) in newtons for every UAV, and the intermediate quantities.

        One call of the compiled kernel (:func:`aerial_print_env.flight.kernel.lee_fleet`) for
        the whole fleet; the thrusts and the info are views of a fresh output array."""
        omega_d, domega_d = ref.omega_d, ref.domega_d
        if omega_d is None or domega_d is None:
            omega_d, domega_d = flat_feedforward(ref)
        out = np.empty((self.n, K.OUT_WIDTH))
        args = (state.position, state.velocity, state.rotation, state.angular_velocity, ref.position,
                ref.velocity, ref.acceleration, ref.yaw, omega_d, domega_d)
        try:
            bad = K.lee_fleet(*args, self._packed, self._gains, self.integral, self._last_saturated, out)
        except TypeError:  # another dtype (float32, int) or a 0-d yaw: convert and retry
            args = tuple(np.asarray(a, np.float64).reshape(s) for a, s in zip(args, _shapes(self.n)))
            bad = K.lee_fleet(*args, self._packed, self._gains, self.integral, self._last_saturated, out)
        if bad and self.on_invalid == "raise":
            raise ControlInputError(self._describe(state, ref, out[:, K.O_BAD] > 0.5))
        return out[:, K.O_THRUSTS], ControlInfo(out, omega_d)

    @staticmethod
    def _describe(state: FleetState, ref: FlatReference, invalid: np.ndarray) -> str:
        """Which UAVs and which input fields are non-finite."""
        parts = []
        for i in np.flatnonzero(invalid):
            bad = [f"state.{k}" for k in ("position", "velocity", "rotation", "angular_velocity")
                   if not np.all(np.isfinite(getattr(state, k)[i]))]
            bad += [f"ref.{k}" for k in ("position", "velocity", "acceleration", "jerk", "snap", "yaw",
                                         "yaw_rate", "yaw_acceleration")
                    if not np.all(np.isfinite(getattr(ref, k)[i]))]
            parts.append(f"UAV {i}: {', '.join(bad) or 'degenerate desired force (|F| = 0)'}")
        return "non-finite controller input: " + "; ".join(parts)
