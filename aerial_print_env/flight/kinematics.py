r"""Arm kinematics: where the nozzle is for a body pose, and where the body must be for a nozzle.

The arm (the paper's Fig. 9): from the body origin B a rigid link of length l_ex runs down the
body's -z axis to the joint G; the joint turns about the body y axis by theta; a second link of
length l_g runs from G to the nozzle tip E. As homogeneous transforms (body -> joint -> nozzle):

    T_BG = [[I, (0, 0, -l_ex)], [0, 1]]
    T_GE = [[R_y(theta), R_y(theta) (0, 0, -l_g)], [0, 1]],   R_y = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    T_BE = T_BG T_GE,  so in the body frame the nozzle sits at
    r(theta) = (-l_g sin(theta), 0, -l_ex - l_g cos(theta))
    and the tool axis (from the tip up the extruder) is R_y(theta) e3 = (sin(theta), 0, cos(theta)).

World frame, body position p_b and attitude R (body -> world):

    forward:  p_n = p_b + R r(theta),   axis = R R_y(theta) e3
    inverse:  p_b = p_n - R r(theta)

The printed Eq. 3 of the paper is garbled in three ways: its M^G_B has a zero rotation block (it
must be the identity), its M^E_G puts the translation (0, 0, -l_g) outside the rotation (that
would place the joint at the nozzle, so theta could not move the tip), and it names the product
M^G_B again; the body-to-nozzle transform is T_BE = T_BG T_GE above and the nozzle-to-body
transform its inverse T_EB = T_GE^-1 T_BG^-1.

The inverse needs the attitude R the controller will hold, which depends on the *body*
acceleration (differential flatness: b3 = (a_b + g e3) / |a_b + g e3|, b1 from the yaw), while the
reference is given for the *nozzle*. With the nozzle below the centre of mass this is the
non-minimum-phase output of a pendulum: linearised about hover, with l = l_ex + l_g cos(theta)
and omega^2 = g / l, the horizontal body motion obeys

    p_b - p_b'' / omega^2 = p_n - R_z(psi) r(theta) - N,

N the (second-order) rest of R r. A causal solution diverges; the bounded one is non-causal: the
body starts to lean before the nozzle turns. :func:`body_reference` solves this two-point
boundary-value problem on the reference's time grid (a tridiagonal system, the discrete
consistency p'' = D2 p holds exactly) and iterates on N with the full nonlinear attitude
(``inversion="stable"``, the default); at convergence forward(p_b, R) = p_n (to 1e-6 m after
six iterations, tested). One approximation remains: the attitude's vertical input is the
nozzle's vertical acceleration, not the body's; they differ by (l (1 - cos tilt))'', second
order in the tilt (of order 1e-2 m/s^2 at printing accelerations, against g), and feeding
it back would close the same non-minimum-phase loop in z.

``inversion="quasi-static"`` is the first approximation: the attitude from the nozzle's own
acceleration, p_b = p_n - R(a_n) r, with the nozzle's derivatives as the body's feed-forward.
It is kept for comparison (``benchmarks/bench_tracking.py``): 30 to 40 times the stable
inversion's RMS error on the benchmark layers, because it ignores that the body must lean before the nozzle turns.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_banded

from .params import GRAVITY


def arm_vector(theta: np.ndarray | float, l_ex: float, l_g: float) -> np.ndarray:
    """r(theta) (..., 3): the nozzle tip in the body frame."""
    th = np.asarray(theta, float)
    return np.stack((-l_g * np.sin(th), np.zeros_like(th), -l_ex - l_g * np.cos(th)), -1)


def forward(body_position: np.ndarray, rotation: np.ndarray, theta: np.ndarray | float,
            l_ex: float, l_g: float) -> tuple[np.ndarray, np.ndarray]:
    """Nozzle position (..., 3) and tool axis (..., 3) for body poses and joint angles."""
    th = np.asarray(theta, float)
    r = arm_vector(th, l_ex, l_g)
    p = np.asarray(body_position, float) + np.einsum("...ij,...j->...i", rotation, r)
    return p, tool_axis(rotation, th)


def tool_axis(rotation: np.ndarray, theta: np.ndarray | float) -> np.ndarray:
    """The flown tool axis (..., 3), world frame: the attitude times the arm's axis (sin th, 0, cos th)."""
    th = np.asarray(theta, float)
    axis_b = np.stack((np.sin(th), np.zeros_like(th), np.cos(th)), -1)
    return np.einsum("...ij,...j->...i", rotation, axis_b)


def body_position(nozzle_position: np.ndarray, rotation: np.ndarray, theta: np.ndarray | float,
                  l_ex: float, l_g: float) -> np.ndarray:
    """Inverse of :func:`forward` for a known attitude: the body origin, (..., 3)."""
    r = arm_vector(theta, l_ex, l_g)
    return np.asarray(nozzle_position, float) - np.einsum("...ij,...j->...i", rotation, r)


def flat_attitude(acceleration: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Attitude (..., 3, 3) of a quadrotor whose body accelerates at ``acceleration`` with ``yaw``."""
    f = np.asarray(acceleration, float) + np.array([0.0, 0.0, GRAVITY])
    b3 = f / np.linalg.norm(f, axis=-1, keepdims=True)
    yaw = np.asarray(yaw, float)
    b1c = np.stack((np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)), -1)
    b2 = np.cross(b3, b1c)
    b2 /= np.linalg.norm(b2, axis=-1, keepdims=True)
    return np.stack((np.cross(b2, b3), b2, b3), -1)


def _second_difference(x: np.ndarray, dt: float) -> np.ndarray:
    """Central second difference along axis 0, the ends copied from their neighbours."""
    d2 = np.empty_like(x)
    d2[1:-1] = (x[2:] - 2.0 * x[1:-1] + x[:-2]) / (dt * dt)
    d2[0], d2[-1] = d2[1], d2[-2]
    return d2


def _stable_inverse(u: np.ndarray, omega2: float, dt: float) -> np.ndarray:
    """The bounded solution of p - p'' / omega^2 = u on a uniform grid, p = u at both ends."""
    n = len(u)
    k = 1.0 / (omega2 * dt * dt)
    ab = np.zeros((3, n))
    ab[0, 2:] = -k
    ab[1, :] = 1.0 + 2.0 * k
    ab[2, :-2] = -k
    ab[1, 0] = ab[1, -1] = 1.0
    ab[0, 1] = 0.0
    ab[2, -2] = 0.0
    return solve_banded((1, 1), ab, u)


def derivatives(x: np.ndarray, dt: float, order: int) -> list[np.ndarray]:
    """[x', x'', ...] up to ``order`` by repeated central differences along axis 0."""
    out, cur = [], x
    for _ in range(order):
        cur = np.gradient(cur, dt, axis=0)
        out.append(cur)
    return out


def body_reference(nozzle_position: np.ndarray, yaw: np.ndarray, dt: float, theta: float,
                   l_ex: float, l_g: float, inversion: str = "stable", iterations: int = 6
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body position and acceleration (K, 3) and attitude (K, 3, 3) on a uniform time grid that
    put the nozzle on ``nozzle_position`` (K, 3); the grid should start and end at rest."""
    p_n = np.asarray(nozzle_position, float)
    yaw = np.asarray(yaw, float)
    if inversion not in ("stable", "quasi-static"):
        raise ValueError(f"inversion must be 'stable' or 'quasi-static', got {inversion!r}")
    r = arm_vector(theta, l_ex, l_g)
    if inversion == "quasi-static":
        rot = flat_attitude(_second_difference(p_n, dt), yaw)
        p_b = p_n - np.einsum("kij,j->ki", rot, r)
        return p_b, _second_difference(p_b, dt), rot
    l_eff = -float(r[2])
    if l_eff <= 0:
        raise ValueError(f"the nozzle must hang below the body (l_ex + l_g cos theta > 0), got {l_eff!r}")
    omega2 = GRAVITY / l_eff
    cy, sy = np.cos(yaw), np.sin(yaw)
    hover = np.stack((cy * r[0] - sy * r[1], sy * r[0] + cy * r[1], np.full_like(yaw, r[2])), -1)
    resid = np.zeros_like(p_n)
    acc_z = _second_difference(p_n[:, 2], dt)
    p_b = acc = rot = None
    for _ in range(max(1, iterations)):
        u = p_n - hover - resid
        p_b = np.empty_like(p_n)
        p_b[:, :2] = _stable_inverse(u[:, :2], omega2, dt)
        p_b[:, 2] = u[:, 2]
        acc = np.empty_like(p_n)
        acc[:, :2] = omega2 * (p_b[:, :2] - u[:, :2])
        acc[:, 2] = acc_z
        rot = flat_attitude(acc, yaw)
        offset = np.einsum("kij,j->ki", rot, r)
        resid = offset - hover
        resid[:, :2] += l_eff / GRAVITY * acc[:, :2]
    return p_b, acc, rot


def _stable_inverse_varying(u: np.ndarray, omega2: np.ndarray, dt: float) -> np.ndarray:
    """:func:`_stable_inverse` with a time-varying omega^2 (K,): row i reads
    p_i - (p_{i-1} - 2 p_i + p_{i+1}) / (omega2_i dt^2) = u_i."""
    n = len(u)
    k = 1.0 / (np.asarray(omega2, float) * dt * dt)
    ab = np.zeros((3, n))
    ab[0, 2:] = -k[1:-1]
    ab[1, :] = 1.0 + 2.0 * k
    ab[2, :-2] = -k[1:-1]
    ab[1, 0] = ab[1, -1] = 1.0
    ab[0, 1] = 0.0
    ab[2, -2] = 0.0
    return solve_banded((1, 1), ab, u)


def body_reference_following(nozzle_position: np.ndarray, tool_axis: np.ndarray, yaw: np.ndarray,
                             theta: np.ndarray, dt: float, l_ex: float, l_g: float, inversion: str = "stable",
                             iterations: int = 8
                             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`body_reference` for an arm whose joint follows the tool axis (K, 3): body position
    and acceleration (K, 3), attitude (K, 3, 3), and the compensated yaw and joint angle (K,) that
    put the nozzle on ``nozzle_position`` with its axis on ``tool_axis``, from the nominal
    (level-body) ``yaw`` and ``theta`` (K,) of :mod:`aerial_print_env.flight.arm`.

    The same bounded inversion with omega^2 = g / l(t), l(t) = l_ex + l_g cos(theta(t)), and the
    yaw and joint angle recomputed from the attitude at every iteration
    (:func:`aerial_print_env.flight.arm.compensate`); the body's vertical acceleration adds the
    joint's own (l_g cos theta)'' of the nominal angle to the nozzle's (the compensated angle's
    would close a loop through the attitude, amplified by the second difference).
    ``"quasi-static"``: the attitude from the nozzle's acceleration."""
    from .arm import compensate

    p_n = np.asarray(nozzle_position, float)
    axis = np.asarray(tool_axis, float)
    yaw_n, theta_n = np.asarray(yaw, float), np.asarray(theta, float)
    if inversion not in ("stable", "quasi-static"):
        raise ValueError(f"inversion must be 'stable' or 'quasi-static', got {inversion!r}")
    if inversion == "quasi-static":
        acc = _second_difference(p_n, dt)
        b3 = flat_attitude(acc, yaw_n)[:, :, 2]
        yaw_c, theta_c = compensate(axis, b3, yaw_n, theta_n)
        rot = flat_attitude(acc, yaw_c)
        p_b = p_n - np.einsum("kij,kj->ki", rot, arm_vector(theta_c, l_ex, l_g))
        return p_b, _second_difference(p_b, dt), rot, yaw_c, theta_c
    yaw_c, theta_c = yaw_n, theta_n
    # the joint's own vertical motion, from the nominal (smooth, planned) angle: fixed across the iterations
    acc_z_n = (_second_difference(p_n[:, 2], dt)
               - _second_difference(arm_vector(theta_n, l_ex, l_g)[:, 2], dt))
    resid = np.zeros_like(p_n)
    p_b = acc = rot = None
    for _ in range(max(1, iterations)):
        r = arm_vector(theta_c, l_ex, l_g)
        l_eff = -r[:, 2]
        if np.any(l_eff <= 0):
            raise ValueError("the nozzle must hang below the body (l_ex + l_g cos theta > 0)")
        omega2 = GRAVITY / l_eff
        cy, sy = np.cos(yaw_c), np.sin(yaw_c)
        hover = np.stack((cy * r[:, 0] - sy * r[:, 1], sy * r[:, 0] + cy * r[:, 1], r[:, 2]), -1)
        u = p_n - hover - resid
        p_b = np.empty_like(p_n)
        p_b[:, :2] = _stable_inverse_varying(u[:, :2], omega2, dt)
        p_b[:, 2] = u[:, 2]
        acc = np.empty_like(p_n)
        acc[:, :2] = omega2[:, None] * (p_b[:, :2] - u[:, :2])
        acc[:, 2] = acc_z_n
        b3 = flat_attitude(acc, yaw_c)[:, :, 2]
        yaw_c, theta_c = compensate(axis, b3, yaw_n, theta_n)
        rot = flat_attitude(acc, yaw_c)
        r_new = arm_vector(theta_c, l_ex, l_g)
        offset = np.einsum("kij,kj->ki", rot, r_new)
        cy, sy = np.cos(yaw_c), np.sin(yaw_c)
        hover_new = np.stack((cy * r_new[:, 0] - sy * r_new[:, 1], sy * r_new[:, 0] + cy * r_new[:, 1],
                              r_new[:, 2]), -1)
        resid = offset - hover_new
        resid[:, :2] += (-r_new[:, 2] / GRAVITY)[:, None] * acc[:, :2]
    return p_b, acc, rot, yaw_c, theta_c
