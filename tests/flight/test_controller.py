"""SE(3) controller: the law's pieces, vectorisation, bad input, and closed loop in MuJoCo."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.config import FleetConfig, FlightConfig
from aerial_print_env.flight.controller import (ControlInputError, SE3Controller, desired_attitude,
                                                flat_feedforward, vee)
from aerial_print_env.flight.params import GRAVITY, VehicleParams
from aerial_print_env.sim.runner import simulate
from aerial_print_env.flight.state import FlatReference, FleetState
from aerial_print_env.flight.trajectory import Reference

FLEET = FleetConfig(count=3)


def _ctrl(n=3, **kw):
    return SE3Controller(VehicleParams.from_fleet(FLEET, n=n), FlightConfig(**kw))


def test_hover_at_equilibrium_gives_weight_over_four():
    c = _ctrl(1)
    p = np.array([[0.0, 0.0, 1.0]])
    thrusts, info = c.compute(FleetState.at_rest(p), FlatReference.hover(p))
    np.testing.assert_allclose(thrusts, c.params.mass[0] * GRAVITY / 4, rtol=1e-12)
    np.testing.assert_allclose(info.e_R, 0.0, atol=1e-15)


def test_position_error_pushes_back():
    c = _ctrl(1)
    thrusts, info = c.compute(FleetState.at_rest([[0.1, 0.0, 1.0]]), FlatReference.hover([[0.0, 0.0, 1.0]]))
    assert info.R_d[0, 0, 2] < 0  # desired thrust axis leans towards -x
    assert info.moment[0, 1] < 0  # pitch moment that tilts b3 towards -x


def _curve(t):
    f = np.array([[np.sin(t), 0.5 * np.cos(2 * t), 9.81 + np.sin(3 * t)]])
    df = np.array([[np.cos(t), -np.sin(2 * t), 3 * np.cos(3 * t)]])
    ddf = np.array([[-np.sin(t), -2 * np.cos(2 * t), -9 * np.sin(3 * t)]])
    return f, df, ddf, np.array([0.3 * t * t]), np.array([0.6 * t]), np.array([0.6])


def test_desired_angular_velocity_and_acceleration_match_finite_differences():
    t, h = 0.7, 1e-5
    rd, w, dw = desired_attitude(*_curve(t))
    rp, wp, _ = desired_attitude(*_curve(t + h))
    rm, wm, _ = desired_attitude(*_curve(t - h))
    np.testing.assert_allclose(w, vee(rd.transpose(0, 2, 1) @ (rp - rm) / (2 * h)), atol=1e-7)
    np.testing.assert_allclose(dw, (wp - wm) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(rd[0].T @ rd[0], np.eye(3), atol=1e-12)


def test_vectorised_equals_one_at_a_time():
    rng = np.random.default_rng(0)
    n = 3
    from scipy.spatial.transform import Rotation
    state = FleetState(rng.normal(size=(n, 3)), rng.normal(size=(n, 3)) * 0.3,
                       Rotation.random(n, random_state=1).as_matrix() * 1.0, rng.normal(size=(n, 3)))
    ref = FlatReference(*(rng.normal(size=(n, 3)) * 0.2 for _ in range(5)), rng.normal(size=n),
                        rng.normal(size=n) * 0.1, rng.normal(size=n) * 0.1)
    thr, info = _ctrl(n).compute(state, ref)
    for i in range(n):
        s1 = FleetState(*(getattr(state, k)[i:i + 1] for k in ("position", "velocity", "rotation", "angular_velocity")))
        r1 = ref.__class__(*(getattr(ref, k)[i:i + 1] for k in ("position", "velocity", "acceleration", "jerk",
                                                                "snap", "yaw", "yaw_rate", "yaw_acceleration")))
        t1, i1 = _ctrl(1).compute(s1, r1)
        np.testing.assert_allclose(t1[0], thr[i], rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(i1.moment[0], info.moment[i], rtol=1e-10, atol=1e-10)


def test_precomputed_feedforward_equals_per_call():
    ref = FlatReference(*(np.full((1, 3), v) for v in (0.0, 0.1, 0.2, 0.3, 0.4)), np.array([0.2]),
                        np.array([0.1]), np.array([0.05]))
    st = FleetState.at_rest([[0.01, 0.0, 0.0]])
    a, _ = _ctrl(1).compute(st, ref)
    w, dw = flat_feedforward(ref)
    b, _ = _ctrl(1).compute(st, replace(ref, omega_d=w, domega_d=dw))
    np.testing.assert_allclose(a, b)


STATE_FIELDS = ("position", "velocity", "rotation", "angular_velocity")
REF_FIELDS = ("position", "velocity", "acceleration", "jerk", "snap", "yaw", "yaw_rate", "yaw_acceleration")


@pytest.mark.parametrize("where,name", [("state", f) for f in STATE_FIELDS] + [("ref", f) for f in REF_FIELDS])
def test_nan_input_raises_naming_uav_and_field(where, name):
    p = np.array([[0.0, 0.0, 1.0]] * 3)
    st, ref = FleetState.at_rest(p), FlatReference.hover(p)
    obj = st if where == "state" else ref
    arr = getattr(obj, name).copy()
    arr[1] = np.nan
    obj = replace(obj, **{name: arr})
    st, ref = (obj, ref) if where == "state" else (st, obj)
    with pytest.raises(ControlInputError, match=f"UAV 1: .*{where}.{name}"):
        _ctrl().compute(st, ref)
    c = SE3Controller(VehicleParams.from_fleet(FLEET, n=3), FlightConfig(), on_invalid="flag")
    thr, info = c.compute(st, ref)
    assert info.invalid.tolist() == [False, True, False]
    assert np.all(thr[1] == 0.0) and np.all(np.isfinite(thr))
    assert np.all(thr[[0, 2]] > 0)


def test_integral_term_winds_up_only_within_its_limit():
    c = _ctrl(1, ki=4.0, integral_limit=0.05)
    for _ in range(1000):
        c.compute(FleetState.at_rest([[0.05, 0.0, 1.0]]), FlatReference.hover([[0.0, 0.0, 1.0]]))
    assert np.abs(c.integral).max() == pytest.approx(0.05)
    c.reset()
    assert not c.integral.any()
    for _ in range(100):  # a saturating error: integration is frozen after the first step
        _, info = c.compute(FleetState.at_rest([[3.0, 0.0, 1.0]]), FlatReference.hover([[0.0, 0.0, 1.0]]))
    assert info.saturated[0] and c.integral[0, 0] == pytest.approx(3.0 * c.dt)


def _hold(p, duration, dt=0.002, step_at=None, step=None):
    t = np.arange(0, duration + dt, dt)
    pos = np.tile(p, (len(t), 1))
    if step_at is not None:
        pos[t >= step_at] += step
    z3 = np.zeros_like(pos)
    z = np.zeros(len(t))
    return Reference(t, pos, z3, z3, z3, z3, z, z, z, z, np.zeros(len(t), bool), np.full(len(t), -1))


@pytest.mark.parametrize("mode", ["rigid", "passive"])
def test_hover_keyframe_holds_within_1mm_for_10s(mode):
    from aerial_print_env.sim.mjcf import start_height
    fleet = FleetConfig(count=1)
    p = np.array([0.0, 0.0, start_height(fleet)])
    res = simulate(_hold(p, 10.0), fleet, FlightConfig(), arm_mode=mode)
    assert res.failure == ""
    assert res.sim_seconds == pytest.approx(10.0, abs=0.02)
    assert np.abs(res.body - p).max() < 1e-3


def test_one_metre_step_settles_with_small_overshoot():
    fleet = FleetConfig(count=1)
    p = np.array([0.0, 0.0, 1.5])
    res = simulate(_hold(p, 8.0, step_at=1.0, step=[1.0, 0.0, 0.0]), fleet, FlightConfig(), arm_mode="rigid")
    x = res.body[:, 0]
    assert x.max() - 1.0 < 0.10  # overshoot below 10 %
    assert abs(x[-1] - 1.0) < 0.01 and np.abs(res.body[-1] - [1.0, 0.0, 1.5]).max() < 0.01
    late = res.t > 5.0
    assert np.abs(x[late] - 1.0).max() < 0.02


def test_hat_vee_cross_agree_with_numpy():
    from aerial_print_env.flight.controller import cross, hat

    rng = np.random.default_rng(5)
    a, b = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    np.testing.assert_allclose(cross(a, b), np.cross(a, b), atol=1e-14)
    np.testing.assert_allclose((hat(a) @ b[:, :, None])[:, :, 0], np.cross(a, b), atol=1e-14)
    np.testing.assert_allclose(vee(hat(a)), a)


# -- the compiled law against an independent, per-UAV numpy transcription of Lee et al. (2010) --------

def _lee_reference(params, i, cfg, dt, x, v, R, W, xd, vd, ad, yaw, Wd, dWd):
    """Thrusts (4,), f, M (3,), e_R, e_Omega, R_d of UAV ``i``, written from the paper's equations."""
    from aerial_print_env.flight.allocation import allocation_matrix

    from .reference_allocation import ReferenceAllocator

    def hat_(a):
        return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])

    def vee_(m):
        return np.array([m[2, 1], m[0, 2], m[1, 0]])

    m, J, c = params.mass[i], params.inertia[i], params.com[i]
    e3 = np.array([0.0, 0.0, 1.0])
    ex, ev = x - xd, v - vd
    integral = np.clip(ex * dt, -cfg.integral_limit, cfg.integral_limit)
    F = m * (-cfg.kx * ex - cfg.kv * ev - cfg.ki * integral + GRAVITY * e3 + ad)
    f = F @ (R @ e3)
    b3 = F / np.linalg.norm(F)
    b1c = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    b2 = np.cross(b3, b1c) / np.linalg.norm(np.cross(b3, b1c))
    Rd = np.column_stack([np.cross(b2, b3), b2, b3])
    eR = 0.5 * vee_(Rd.T @ R - R.T @ Rd)
    eW = W - R.T @ Rd @ Wd
    M = (-cfg.kR * J @ eR - cfg.kOmega * J @ eW + np.cross(W, J @ W)
         - J @ (hat_(W) @ R.T @ Rd @ Wd - R.T @ Rd @ dWd) + m * GRAVITY * np.cross(c, R.T @ e3))
    A = allocation_matrix(params.rotor_arm[i], params.torque_coefficient[i])
    T = np.linalg.solve(A, np.r_[f, M])
    saturated = bool(np.any(T < 0) or np.any(T > params.max_thrust[i]))
    if saturated:  # the priority rules of the Allocator (tested on their own in test_allocation)
        T = ReferenceAllocator(params.rotor_arm[i], params.torque_coefficient[i], params.max_thrust[i]).allocate(
            np.array([f]), M[None]).thrusts[0]
    return T, f, M, eR, eW, Rd, saturated


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2 ** 32 - 1), st.integers(1, 4), st.sampled_from([0.0, 3.0]), st.floats(-4.0, 0.5),
       st.floats(-4.0, -0.2))
def test_compiled_law_equals_an_independent_transcription(seed, n, ki, log_scale, log_tilt):
    """Random states and references, from near hover (the closed-form allocation) to far off
    (tilted, fast: saturated), with and without the integral term."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    scale, tilt = 10.0 ** log_scale, 10.0 ** log_tilt
    cfg = FlightConfig(ki=ki)
    params = VehicleParams.from_fleet(FLEET, n=n, material_m3=rng.uniform(0.0, 1.0, n) * FLEET.capacities_m3[0])
    ctrl = SE3Controller(params, cfg, on_invalid="raise")
    yaw = rng.uniform(-np.pi, np.pi, n)
    rot = (Rotation.from_euler("z", yaw[:, None]) * Rotation.from_rotvec(rng.normal(size=(n, 3)) * tilt)).as_matrix()
    rate = 0.1 * scale  # the yaw authority is small: larger rate errors saturate the yaw moment
    state = FleetState(rng.normal(size=(n, 3)), rng.normal(size=(n, 3)) * scale, rot,
                       rng.normal(size=(n, 3)) * rate)
    ref = FlatReference(state.position + rng.normal(size=(n, 3)) * 0.2 * scale, rng.normal(size=(n, 3)) * scale,
                        rng.normal(size=(n, 3)) * 2.0 * scale, np.zeros((n, 3)), np.zeros((n, 3)), yaw,
                        np.zeros(n), np.zeros(n), rng.normal(size=(n, 3)) * rate, rng.normal(size=(n, 3)) * rate)
    thrusts, info = ctrl.compute(state, ref)
    for i in range(n):
        T, f, M, eR, eW, Rd, sat = _lee_reference(params, i, cfg, ctrl.dt, state.position[i], state.velocity[i],
                                                  state.rotation[i], state.angular_velocity[i], ref.position[i],
                                                  ref.velocity[i], ref.acceleration[i], ref.yaw[i], ref.omega_d[i],
                                                  ref.domega_d[i])
        for got, want in ((thrusts[i], T), (info.thrust[i], f), (info.moment[i], M), (info.e_R[i], eR),
                          (info.e_Omega[i], eW), (info.R_d[i], Rd)):
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
        assert bool(info.saturated[i]) == sat


def test_other_dtypes_and_layouts_give_the_same_thrusts():
    rng = np.random.default_rng(3)
    state = FleetState(rng.normal(size=(2, 3)), rng.normal(size=(2, 3)), np.tile(np.eye(3), (2, 1, 1)),
                       rng.normal(size=(2, 3)))
    ref = FlatReference.hover(np.zeros((2, 3)))
    a, _ = _ctrl(2).compute(state, ref)
    f32 = FleetState(*(getattr(state, k).astype(np.float32) for k in STATE_FIELDS))
    b, _ = _ctrl(2).compute(f32, ref)
    np.testing.assert_allclose(a, b, rtol=1e-5)
    wide = np.zeros((2, 9))
    wide[:, 3:6] = state.position  # a strided view, as the fleet simulator's pool rows are
    c, _ = _ctrl(2).compute(replace(state, position=wide[:, 3:6]), ref)
    np.testing.assert_array_equal(a, c)
