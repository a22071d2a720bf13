"""The residual's low-pass and the action-rate term: the filter's response, the term's value, and
both in the single, fleet and batched envs (a chattering action shakes the nozzle less when filtered)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aerial_print_env.config import load_config
from aerial_print_env.config.env import EnvConfig
from aerial_print_env.config.schema import ConfigError
from aerial_print_env.envs.action_shaping import ActionShaping
from aerial_print_env.envs.parallel import parallel_env
from aerial_print_env.envs.single import AerialPrintEnv


def test_off_by_default_the_action_is_applied_as_given() -> None:
    s = ActionShaping(2, EnvConfig(), 0.1)
    a = np.full((2, 6), 0.4)
    assert not s.filters and not s.rates
    assert s.apply(a) is a and s.rate_term(a) is None


def test_the_filter_is_first_order_with_its_time_constant() -> None:
    dt, tau = 0.1, 0.5
    s = ActionShaping(1, EnvConfig(residual_filter_s=tau), dt)
    a = np.array([[1.0, -1.0, 0.5, 0.0, 0.2, -0.2]])
    for k in range(1, 11):
        u = s.apply(a)
        np.testing.assert_allclose(u, a * (1.0 - math.exp(-k * dt / tau)), rtol=1e-12)
    assert u is not s.applied  # a copy: the caller may keep it
    s.reset(np.array([True]))
    assert not s.applied.any() and not s.last.any()


def test_the_rate_term_is_the_mean_squared_change() -> None:
    s = ActionShaping(2, EnvConfig(reward_action_rate=0.5), 0.1)
    a0 = np.array([[0.2] * 6, [0.0] * 6])
    np.testing.assert_allclose(s.rate_term(a0), [-0.5 * 0.04, 0.0])  # from zero at reset
    a1 = np.array([[-0.2] * 6, [0.0, 0.0, 0.0, 0.0, 0.0, 0.6]])
    np.testing.assert_allclose(s.rate_term(a1), [-0.5 * 0.16, -0.5 * 0.36 / 6])
    s.reset(np.array([False, True]))
    np.testing.assert_array_equal(s.last[0], a1[0])
    assert not s.last[1].any()


def test_settings_are_checked() -> None:
    with pytest.raises(ConfigError, match="residual_filter_s"):
        load_config(None, {"env": {"residual_filter_s": -1.0}})
    with pytest.raises(ConfigError, match="reward_action_rate"):
        load_config(None, {"env": {"reward_action_rate": -0.1}})


def _nozzle_path(kwargs, actions: np.ndarray, **env) -> tuple[np.ndarray, list[dict], np.ndarray]:
    e = AerialPrintEnv(**kwargs(start="segment", max_episode_s=5.0, **env))
    obs, _ = e.reset(seed=4)
    path, infos, last = [], [], obs
    for a in actions:
        last, _, te, tr, info = e.step(a)
        assert not (te or tr)
        path.append(e.sim.nozzle[0].copy())
        infos.append(info)
    return np.array(path), infos, last


def test_a_chattering_action_shakes_the_nozzle_less_when_filtered(kwargs) -> None:
    """+-1 on the position residual alternating every policy step: unfiltered the nozzle shakes by
    about a millimetre; through a 0.5 s low-pass by less than half of that."""
    steps = 40
    chatter = np.zeros((steps, 6), np.float32)
    chatter[:, 3] = np.where(np.arange(steps) % 2 == 0, 1.0, -1.0)
    calm, _, _ = _nozzle_path(kwargs, np.zeros((steps, 6), np.float32))
    raw, _, _ = _nozzle_path(kwargs, chatter)
    filtered, _, obs = _nozzle_path(kwargs, chatter, residual_filter_s=0.5, observe_previous_action=True)
    shake_raw = np.abs(raw - calm).max()
    shake_filtered = np.abs(filtered - calm).max()
    assert shake_raw > 0.8e-3  # a 2 cm residual at full scale, every 20 ms: the loop passes about 1 mm
    assert shake_filtered < 0.5 * shake_raw  # measured: 1.08 mm raw, 0.33 mm filtered
    # the previous action observed is the residual the controller got, not the policy's raw one
    env = AerialPrintEnv(**kwargs(start="segment", max_episode_s=5.0, residual_filter_s=0.5))
    alpha = 1.0 - math.exp(-env.dt / 0.5)
    u = 0.0
    for a in chatter[:, 3]:
        u += alpha * (a - u)
    assert obs[-6 + 3] == pytest.approx(u, rel=1e-6)
    assert abs(u) < 0.5


def test_the_rate_term_is_in_the_reward_and_its_info(kwargs) -> None:
    steps = 6
    acts = np.zeros((steps, 6), np.float32)
    acts[:, 0] = [0.5, 0.5, -0.5, 0.0, 0.0, 0.3]
    _, base, _ = _nozzle_path(kwargs, acts)
    _, rated, _ = _nozzle_path(kwargs, acts, reward_action_rate=2.0)
    prev = np.concatenate([[0.0], acts[:-1, 0]])
    expect = -2.0 * (acts[:, 0] - prev) ** 2 / 6
    got = np.array([i["reward_action_rate"] for i in rated])
    np.testing.assert_allclose(got, expect, rtol=1e-6)
    assert all(i["reward_action_rate"] == 0.0 for i in base)
    for b, r in zip(base, rated):  # the same flight: the term changes the reward only
        assert b["reward_deposition"] == r["reward_deposition"] and b["reward_tracking"] == r["reward_tracking"]


def test_the_fleet_env_filters_and_rates_every_agent(kwargs) -> None:
    kw = kwargs(control_mode="residual", max_episode_s=2.0)
    ref = parallel_env(**kw)
    env = parallel_env(**kwargs(control_mode="residual", max_episode_s=2.0, residual_filter_s=0.2,
                                reward_action_rate=1.0))
    ref.reset(seed=0)
    env.reset(seed=0)
    act = np.array([0.6, 0, 0, 0, 0, 0], np.float32)
    _, _, _, _, info = env.step({a: act for a in env.agents})
    ref.step({a: act for a in ref.agents})
    assert info["uav_0"]["reward_action_rate"] == pytest.approx(-0.36 / 6)
    _, _, _, _, info = env.step({a: act for a in env.agents})
    assert info["uav_0"]["reward_action_rate"] == 0.0  # the same action again costs nothing
    alpha = 1.0 - math.exp(-env.dt / 0.2)
    np.testing.assert_allclose(env.shaping.applied[:, 0], float(act[0]) * (1.0 - (1.0 - alpha) ** 2), rtol=1e-12)
    assert not np.array_equal(env.sim.data.qpos, ref.sim.data.qpos)  # the filtered residual flew
    env.reset(seed=0)
    assert not env.shaping.applied.any() and not env.shaping.last.any()


def test_the_observer_base_needs_the_commanded_filtered_error() -> None:
    with pytest.raises(ConfigError, match="residual_base.*error_filter_s > 0 .got 0.0"):
        load_config(None, {"env": {"residual_base": "observer"}})
    with pytest.raises(ConfigError, match="error_filter_reference = 'commanded' .got 'plan'"):
        load_config(None, {"env": {"residual_base": "observer", "error_filter_s": 1.0}})


def test_the_observer_base_adds_the_dob_offset_and_clips() -> None:
    cfg = EnvConfig(residual_base="observer", error_filter_s=1.0, error_filter_reference="commanded",
                    residual_position=0.01)
    s = ActionShaping(2, cfg, 0.1)
    a = np.zeros((2, 6))
    a[1, 3] = 0.9
    err = np.array([[0.002, -0.004, 0.0], [-0.005, 0.0, 0.03]])
    u = s.apply(a, err)
    np.testing.assert_allclose(u[0], [0, 0, 0, -0.2, 0.4, 0.0])
    np.testing.assert_allclose(u[1], [0, 0, 0, 1.0, 0.0, -1.0])  # 0.9 + 0.5 clipped; -3 clipped


def test_a_zero_action_on_the_observer_base_flies_se3_dob(kwargs) -> None:
    """The in-env observer with a zero action and the se3_dob controller (reading the float32
    observation) fly the same episode, to float32 rounding."""
    from aerial_print_env.evaluation.controllers import observer_actor

    memory = dict(error_filter_s=0.5, error_filter_reference="commanded", scenario="disturbed", start="segment",
                  max_episode_s=3.0)
    dob_env = AerialPrintEnv(**kwargs(**{k: v for k, v in memory.items() if k != "scenario"}), scenario="disturbed")
    base_env = AerialPrintEnv(**kwargs(residual_base="observer", **{k: v for k, v in memory.items()
                                                                     if k != "scenario"}), scenario="disturbed")
    act = observer_actor(dob_env.action_space, dob_env.config.env)
    obs, _ = dob_env.reset(seed=7)
    base_env.reset(seed=7)
    zero = np.zeros(6, np.float32)
    moved = 0.0
    for _ in range(100):
        obs, _, te, tr, _ = dob_env.step(act(obs))
        base_env.step(zero)
        if te or tr:
            break
        np.testing.assert_allclose(base_env.sim.nozzle, dob_env.sim.nozzle, atol=2e-6)
        moved = max(moved, float(np.abs(base_env.shaping.applied).max()), float(np.abs(base_env.memory.action).max()))
    assert moved > 0.05  # the observer did act


@pytest.mark.parametrize("base", ["force_observer", "force_observer_tick"])
def test_the_force_observer_base_needs_the_setpoint_filter_and_the_force(base: str) -> None:
    with pytest.raises(ConfigError, match=f"'{base}' needs.*error_filter_reference = 'setpoint' .got"
                                          " 'commanded'.*observe_disturbance = true .got False"):
        load_config(None, {"env": {"residual_base": base, "error_filter_s": 1.0,
                                   "error_filter_reference": "commanded"}})


def test_the_tick_base_offsets_the_setpoint_and_leaves_the_force_to_the_simulator() -> None:
    """On ``force_observer_tick`` the shaping adds the observer's offset only; the force is fed forward
    by the simulator at every tick, within ``residual_acceleration`` (``tick_feed_forward``)."""
    cfg = EnvConfig(residual_base="force_observer_tick", error_filter_s=1.0, error_filter_reference="setpoint",
                    observe_disturbance=True, residual_position=0.01, residual_acceleration=0.1)
    s = ActionShaping(1, cfg, 0.1)
    u = s.apply(np.zeros((1, 6)), np.array([[0.002, 0.0, 0.0]]), np.array([[0.05, 0.0, 0.0]]))
    np.testing.assert_allclose(u[0], [0.0, 0.0, 0.0, -0.2, 0.0, 0.0])
    assert s.tick_feed_forward == 0.1 and ActionShaping(1, EnvConfig(), 0.1).tick_feed_forward == 0.0


def test_the_fleet_env_feeds_every_tick_forward_on_the_tick_base(kwargs) -> None:
    """The fleet env passes the tick base's bound to its simulator: a zero action on the tick base
    flies other trajectories than on the step base, and its reading is the last tick's force per kg."""
    from aerial_print_env.sim.force_sensor import vehicle_masses

    memory = dict(control_mode="residual", error_filter_s=1.0, error_filter_reference="setpoint",
                  observe_disturbance=True, max_episode_s=30.0)
    envs = {b: parallel_env(scenario="disturbed", **kwargs(residual_base=b, **memory))
            for b in ("force_observer", "force_observer_tick")}
    for e in envs.values():
        e.reset(seed=0)
    zero = np.zeros(6, np.float32)
    for _ in range(400):
        for e in envs.values():
            e.step({a: zero for a in e.agents})
    tick, step = envs["force_observer_tick"].sim, envs["force_observer"].sim
    assert np.abs(tick.pos - step.pos).max() > 1e-6
    mass = vehicle_masses(tick.model, tick.index.body)
    np.testing.assert_array_equal(tick.tick_force, tick.step_force.last / mass[:, None])
    assert not step.tick_force.any()  # the step base never reads a tick


def test_the_force_observer_base_feeds_the_force_forward_and_clips() -> None:
    cfg = EnvConfig(residual_base="force_observer", error_filter_s=1.0, error_filter_reference="setpoint",
                    observe_disturbance=True, residual_position=0.01, residual_acceleration=0.1)
    s = ActionShaping(2, cfg, 0.1)
    err = np.array([[0.002, -0.004, 0.0], [0.0, 0.0, 0.0]])
    force = np.array([[0.02, -0.05, 0.0], [0.3, 0.0, -0.01]])
    u = s.apply(np.zeros((2, 6)), err, force)
    np.testing.assert_allclose(u[0], [-0.2, 0.5, 0.0, -0.2, 0.4, 0.0])
    np.testing.assert_allclose(u[1], [-1.0, 0.0, 0.1, 0.0, 0.0, 0.0])  # -3 clipped


def test_a_zero_action_on_the_force_observer_base_flies_se3_fob(kwargs) -> None:
    """As for se3_dob: the in-env force observer with a zero action and se3_fob (reading the float32
    observation) fly the same episode, to float32 rounding, in a wind whose force they feed forward."""
    from aerial_print_env.evaluation.controllers import observer_actor

    memory = dict(error_filter_s=0.5, error_filter_reference="setpoint", observe_disturbance=True, start="segment",
                  max_episode_s=3.0, residual_acceleration=0.1)
    fob_env = AerialPrintEnv(**kwargs(**memory), scenario="disturbed")
    base_env = AerialPrintEnv(**kwargs(residual_base="force_observer", **memory), scenario="disturbed")
    act = observer_actor(fob_env.action_space, fob_env.config.env, feed_forward=True)
    obs, _ = fob_env.reset(seed=7)
    base_env.reset(seed=7)
    zero = np.zeros(6, np.float32)
    fed = 0.0
    for _ in range(100):
        a = act(obs)
        fed = max(fed, float(np.abs(a[:3]).max()))
        obs, _, te, tr, _ = fob_env.step(a)
        base_env.step(zero)
        if te or tr:
            break
        np.testing.assert_allclose(base_env.sim.nozzle, fob_env.sim.nozzle, atol=2e-6)
    assert fed > 0.01  # the force was fed forward


def test_the_fleet_env_starts_each_print_with_a_clear_filter(kwargs) -> None:
    """A UAV's residual filter and last action are cleared as its print starts, as a single-env
    episode starts: the filter's state is what the observation's previous action shows (0 then)."""
    from aerial_print_env.sim.mission import Phase

    env = parallel_env(**kwargs(control_mode="residual", max_episode_s=30.0, residual_filter_s=0.2))
    env.reset(seed=0)
    act = np.array([0.6, 0, 0, 0, 0, 0], np.float32)
    for _ in range(1500):
        before = env.sim.mission.phase.copy()
        env.step({a: act for a in env.agents})
        starts = (before != Phase.PRINT) & (env.sim.mission.phase == Phase.PRINT)
        if starts.any():
            break
    assert starts.any(), "no print started"
    assert not env.shaping.applied[starts].any() and not env.shaping.last[starts].any()
    assert env.shaping.applied[~starts, 0] == pytest.approx(0.6)  # the others' filters run on
    env.step({a: act for a in env.agents})
    alpha = 1.0 - math.exp(-env.dt / 0.2)
    np.testing.assert_allclose(env.shaping.applied[starts, 0], alpha * float(act[0]), rtol=1e-12)  # one step from 0


def test_the_tick_feed_forward_acts_on_the_last_ticks_force(kwargs) -> None:
    """``residual_base: force_observer_tick``: every controller tick's acceleration residual is the
    action's plus minus the force sensor's reading of the tick before (over the vehicle's mass, within
    the residual's bound), and that reading is the tick's external force per kg (exact in disturbed)."""
    from aerial_print_env.envs.common import ACTION_ACC
    from aerial_print_env.sim.force_sensor import vehicle_masses
    from aerial_print_env.sim.references import BODY_ACC

    rate = load_config().flight.controller_rate_hz  # one tick per policy step: each step's residual is one tick's
    env = AerialPrintEnv(scenario="disturbed", **kwargs(start="segment", max_episode_s=1.0, policy_rate_hz=rate,
                                                        error_filter_s=1.0, error_filter_reference="setpoint",
                                                        observe_disturbance=True, residual_base="force_observer_tick"))
    bound = env.config.env.residual_acceleration
    env.reset(seed=4)
    sim = env.sim
    acts = np.random.default_rng(0).uniform(-0.5, 0.5, (30, 6)).astype(np.float32)
    fed = 0.0
    for a in acts:
        before, rows = sim.tick_force.copy(), sim.reference_rows().copy()
        env.step(a)
        expect = np.clip(a[ACTION_ACC].astype(np.float64) * bound + np.clip(-before, -bound, bound), -bound, bound)
        np.testing.assert_allclose(sim.last_rows[:, BODY_ACC] - rows[:, BODY_ACC], expect, atol=1e-12)
        mass = vehicle_masses(sim.model, sim.index.body)
        np.testing.assert_array_equal(sim.tick_force, sim.step_force.last / mass[:, None])
        fed = max(fed, float(np.abs(before).max()))
    assert fed > 1e-3  # the wind's force was there to feed forward


def test_the_tick_base_needs_a_bound_and_se3_fob_tick_needs_the_tick_base() -> None:
    """A zero bound would switch the feed-forward off unseen, and ``se3_fob_tick``'s zero action flies
    plain SE(3) in an env without the tick base: both are refused by name."""
    import gymnasium as gym

    from aerial_print_env.evaluation.controllers import ControllerSpec, make_actor

    with pytest.raises(ConfigError, match="'force_observer_tick'.*residual_acceleration, which must be > 0, got 0.0"):
        load_config(None, {"env": {"residual_base": "force_observer_tick", "error_filter_s": 1.0,
                                   "error_filter_reference": "setpoint", "observe_disturbance": True,
                                   "residual_acceleration": 0.0}})
    spec = ControllerSpec("se3_fob_tick", observer=True, feed_forward=True, per_tick=True)
    space = gym.spaces.Box(-1.0, 1.0, (6,), np.float32)
    with pytest.raises(ValueError, match="needs env.residual_base = 'force_observer_tick', got 'none'"):
        make_actor(spec, space, EnvConfig())
    tick = EnvConfig(residual_base="force_observer_tick", error_filter_s=1.0, error_filter_reference="setpoint",
                     observe_disturbance=True)
    assert not make_actor(spec, space, tick)(np.zeros(3)).any()
