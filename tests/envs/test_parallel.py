"""The PettingZoo fleet env: API and seed tests, residual = classical, bad actions, crashes, render."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from aerial_print_env.config import ConfigError
from aerial_print_env.envs.observation import obs_dim
from aerial_print_env.envs.parallel import AerialPrintParallelEnv, parallel_env
from aerial_print_env.sim.failures import Failure
from aerial_print_env.sim.mission import ChunkState


def test_pettingzoo_parallel_api(kwargs) -> None:
    env = parallel_env(**kwargs(control_mode="residual", max_episode_s=6.0, action_out_of_bounds="clip"))
    parallel_api_test(env, num_cycles=300)


def test_pettingzoo_seed(kwargs) -> None:
    kw = kwargs(control_mode="residual", max_episode_s=2.0)
    parallel_seed_test(lambda: parallel_env(**kw), num_cycles=50)


def test_package_level_factory(kwargs) -> None:
    import aerial_print_env

    env = aerial_print_env.parallel_env(**kwargs())
    assert isinstance(env, AerialPrintParallelEnv)
    assert env.possible_agents == ["uav_0", "uav_1"]
    assert env.dt == pytest.approx(0.02)
    assert env.observation_space("uav_0").shape == (obs_dim(env.config.env),)
    assert env.action_space("uav_1").shape == (6,)


def run(env: AerialPrintParallelEnv, seed: int, steps: int, action=None) -> list:
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        if not env.agents:
            break
        act = {a: (np.zeros(6, np.float32) if action is None else action) for a in env.agents}
        obs, rew, term, trunc, info = env.step(act)
        out.append((obs, rew, term, trunc))
    return out


def _same(a, b) -> None:
    assert len(a) == len(b)
    np.testing.assert_array_equal(a[0]["uav_0"], b[0]["uav_0"])
    for x, y in zip(a[1:], b[1:]):
        assert x[0].keys() == y[0].keys()
        for k in x[0]:
            np.testing.assert_array_equal(x[0][k], y[0][k])
        assert x[1] == y[1] and x[2] == y[2] and x[3] == y[3]


def test_zero_residual_reproduces_classical(kwargs) -> None:
    classical = parallel_env(**kwargs(max_episode_s=14.0))
    residual = parallel_env(**kwargs(control_mode="residual", max_episode_s=14.0))
    a = run(classical, 5, 700)
    b = run(residual, 5, 700)
    _same(a, b)
    np.testing.assert_array_equal(classical.sim.data.qpos, residual.sim.data.qpos)
    np.testing.assert_array_equal(classical.sim.deposition.centre, residual.sim.deposition.centre)
    assert classical.sim.deposition.count > 0  # the window reaches the printing


def test_nonzero_residual_changes_the_flight(kwargs) -> None:
    env = parallel_env(**kwargs(control_mode="residual", max_episode_s=2.0))
    ref = parallel_env(**kwargs(control_mode="residual", max_episode_s=2.0))
    run(env, 0, 50, np.array([0.5, 0, 0, 0, 0, 0], np.float32))
    run(ref, 0, 50)
    assert not np.array_equal(env.sim.data.qpos, ref.sim.data.qpos)


def test_same_seed_same_episode_under_disturbances(kwargs) -> None:
    kw = kwargs(max_episode_s=3.0)
    a = run(parallel_env(scenario="disturbed", **kw), 11, 150)
    b = run(parallel_env(scenario="disturbed", **kw), 11, 150)
    c = run(parallel_env(scenario="disturbed", **kw), 12, 150)
    _same(a, b)
    assert not np.array_equal(a[-1][0]["uav_0"], c[-1][0]["uav_0"])


@pytest.mark.parametrize("bad, match", [
    (np.array([np.nan, 0, 0, 0, 0, 0]), "non-finite"),
    (np.array([2.0, 0, 0, 0, 0, 0]), "outside"),
    (np.zeros(5), "shape"),
])
def test_bad_actions_are_refused(kwargs, bad, match) -> None:
    env = parallel_env(**kwargs(control_mode="residual"))
    env.reset(seed=0)
    acts = {a: np.zeros(6) for a in env.agents}
    acts["uav_1"] = bad
    with pytest.raises(ValueError, match=match):
        env.step(acts)
    with pytest.raises(ValueError, match="no action"):
        env.step({"uav_0": np.zeros(6)})


def test_out_of_range_actions_clip_when_asked(kwargs) -> None:
    clip = parallel_env(**kwargs(control_mode="residual", action_out_of_bounds="clip"))
    edge = parallel_env(**kwargs(control_mode="residual"))
    run(clip, 0, 30, np.full(6, 5.0, np.float32))
    run(edge, 0, 30, np.full(6, 1.0, np.float32))
    np.testing.assert_array_equal(clip.sim.data.qpos, edge.sim.data.qpos)


def test_unknown_keyword_is_an_error(kwargs) -> None:
    with pytest.raises(ConfigError, match="unknown keyword 'colour'"):
        parallel_env(colour="red", **kwargs())
    with pytest.raises(ConfigError, match="env.policy_rate_hz"):
        parallel_env(**kwargs(policy_rate_hz=-1.0))


def test_rates_must_nest(kwargs) -> None:
    with pytest.raises(ConfigError, match="integer multiple"):
        parallel_env(**kwargs(policy_rate_hz=30.0))


def test_a_crash_terminates_only_that_agent(kwargs) -> None:
    env = parallel_env(**kwargs(control_mode="residual", max_episode_s=30.0, residual_acceleration=30.0))
    env.reset(seed=0)
    crashed = None
    for _ in range(500):
        # uav_0 is pushed down hard as it takes off; uav_1 flies on
        obs, rew, term, trunc, info = env.step({a: np.array([0, 0, -1.0 if a == "uav_0" else 0.0, 0, 0, 0])
                                                for a in env.agents})
        if term.get("uav_0"):
            crashed = (rew, term, info)
            break
    assert crashed is not None, "uav_0 never crashed"
    rew, term, info = crashed
    assert info["uav_0"]["failure"] in {f.reason for f in Failure if f != Failure.NONE}
    assert rew["uav_0"] <= -env.config.env.crash_penalty + 1.0
    # uav_1 waited on its pad for chunk 1, which rests on chunk 0: the crash abandons it, so uav_1
    # ends its mission on the ground, not crashed and not penalised
    assert info["uav_1"]["failure"] in ("", Failure.NONE.reason)
    assert rew["uav_1"] > -1.0
    assert env.sim.mission.log[1].state == ChunkState.ABANDONED
    if not term["uav_1"]:
        assert env.agents == ["uav_1"]
        obs, rew, term, trunc, info = env.step({"uav_1": np.zeros(6)})
        assert list(obs) == ["uav_1"]


@pytest.mark.slow
def test_classical_episode_prints_the_plan(kwargs) -> None:
    env = parallel_env(**kwargs())
    env.reset(seed=0)
    info, finished = {}, set()
    while env.agents:
        _, _, term, trunc, info = env.step({})
        finished |= {a for a in info if info[a].get("finished")}
        assert not any(trunc.values())
    assert finished == {"uav_0", "uav_1"}
    last = next(iter(info.values()))
    m = last["metrics"]
    assert m["crashes"] == 0 and m["chunks_done"] == 2
    assert m["coverage"] > 0.95 and m["precision"] > 0.95
    assert m["material_ratio"] == pytest.approx(1.0, rel=1e-6)
    assert m["rms_mm"] < 3.0
    per = last["chunk_metrics"]
    assert set(per) == {0, 1} and per[1]["start_s"] >= per[0]["end_s"]  # chunk 1 rests on chunk 0


def test_render_returns_a_nonblank_image(kwargs) -> None:
    env = parallel_env(render_mode="rgb_array", **kwargs(render_width=160, render_height=120))
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert img.std() > 5.0


def test_memory_fields_of_the_observation(kwargs) -> None:
    """With the memory fields on, a printing agent observes the filtered nozzle error and its previous
    action; an agent that is not printing has a clear memory, so each print starts from it."""
    env = parallel_env(**kwargs(control_mode="residual", max_episode_s=30.0, error_filter_s=0.5,
                                observe_previous_action=True))
    base = parallel_env(**kwargs(control_mode="residual", max_episode_s=2.0))
    assert env.observation_space("uav_0").shape == (obs_dim(base.config.env) + 9,)
    obs, info = env.reset(seed=0)
    np.testing.assert_array_equal(obs["uav_0"][-9:], 0.0)
    zero = np.zeros(6, np.float32)
    while info["uav_0"]["phase"] != "print":
        obs, _, _, _, info = env.step({a: zero for a in env.agents})
    act = np.array([0.1, -0.2, 0.3, 0.0, 0.05, -0.05], np.float32)
    for _ in range(20):
        obs, _, _, _, info = env.step({a: act for a in env.agents})
    assert info["uav_0"]["phase"] == "print" and info["uav_1"]["phase"] != "print"
    np.testing.assert_allclose(obs["uav_0"][-6:], act, atol=1e-7)
    assert np.all(np.isfinite(obs["uav_0"][-9:-6])) and np.any(obs["uav_0"][-9:-6] != 0.0)
    np.testing.assert_array_equal(obs["uav_1"][-9:], 0.0)  # not printing: nothing remembered
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs["uav_0"][-9:], 0.0)  # a new episode forgets


def test_state_is_in_state_space(kwargs) -> None:
    env = parallel_env(**kwargs(max_episode_s=2.0))
    env.reset(seed=0)
    space = env.state_space
    assert space.dtype == np.float32
    for _ in range(20):
        s = env.state()
        assert s.shape == space.shape and s.dtype == space.dtype
        assert space.contains(s)
        env.step({})
    assert space.shape == (env.sim.model.nq + env.sim.model.nv + env.sim.n + 1,)


def test_fleet_view_follows_the_mission_phases(kwargs) -> None:
    """Every agent's info holds one view of the whole fleet; it follows the mission: docked at the
    start, the bottom chunk's UAV flies and prints while the top chunk's UAV still waits."""
    from aerial_print_env.envs.fleet_view import FleetView
    from aerial_print_env.sim.mission import Phase

    env = parallel_env(**kwargs(max_episode_s=40.0))
    _, info = env.reset(seed=0)
    view = info["uav_0"]["fleet"]
    assert isinstance(view, FleetView) and info["uav_1"]["fleet"] is view
    assert set(view.docked) | set(view.done) == set(env.possible_agents) and not view.flying
    seen_printing: set[str] = set()
    while env.agents:
        _, _, _, _, info = env.step({})
        if not info:
            break
        view = next(iter(info.values()))["fleet"]
        phase = env.sim.mission.phase
        for i, a in enumerate(env.possible_agents):
            assert (a in view.printing) == (phase[i] == Phase.PRINT)
            assert (a in view.holding) == (phase[i] == Phase.HOLD)
            assert (a in view.flying) == bool(env.sim.mission.flying[i])
            assert (a in view.done) == (phase[i] == Phase.FINISHED)
        assert set(view.printing) <= set(view.flying) and set(view.holding) <= set(view.flying)
        assert sum(view.counts()[k] for k in ("flying", "docked", "done", "failed")) == len(env.possible_agents)
        seen_printing |= set(view.printing)
    assert seen_printing  # somebody printed within the episode


def test_fleet_view_lists_failed_agents_after_they_terminate(kwargs) -> None:
    env = parallel_env(**kwargs(control_mode="residual", max_episode_s=30.0, residual_acceleration=30.0))
    env.reset(seed=0)
    for _ in range(500):
        _, _, term, _, info = env.step({a: np.array([0, 0, -1.0 if a == "uav_0" else 0.0, 0, 0, 0])
                                        for a in env.agents})
        if term.get("uav_0"):
            break
    assert info["uav_1"]["fleet"].failed == ("uav_0",)
    assert "uav_0" not in info["uav_1"]["fleet"].flying


def test_preset_picks_the_base_config_and_is_checked() -> None:
    from aerial_print_env.config import load_config
    from aerial_print_env.envs.presets import PRESETS, apply_preset

    got = apply_preset({"preset": "concurrent", "scenario": "disturbed"})
    assert got == {"config": "ring", "scenario": "disturbed"}
    assert load_config(PRESETS["concurrent"].config).mesh == "ring"
    assert load_config(PRESETS["paper"].config).mesh == "dome"
    with pytest.raises(ConfigError, match="unknown preset 'ringg'"):
        apply_preset({"preset": "ringg"})
    with pytest.raises(ConfigError, match="not both"):
        parallel_env(preset="concurrent", config="dome")


def test_a_small_part_prints_to_the_end_within_the_time_limit(cache: str) -> None:
    """A part that prints in seconds while its flights take a minute: the time limit counts the
    mission's own flights (rest-to-rest legs up to the cruise altitude and down, out and back), not
    only the schedule's straight transits, so the UAV lands before the episode is truncated."""
    from aerial_print_env.envs.small_world import SMALL_OVERRIDES, stacked_plan

    plan = stacked_plan(size=(0.05, 0.04, 0.012))
    fleet = {**SMALL_OVERRIDES["fleet"], "pad_radius": 6.0}  # pads 6 m out: a minute of flight each way
    env = parallel_env(plan=plan, overrides={**SMALL_OVERRIDES, "fleet": fleet}, cache_dir=cache)
    env.reset(seed=0)
    mission = env.sim.mission
    flights = sum(2 * mission.transit_bound(s.chunk_id) for s in env.assets.graph.schedule.slots)
    assert flights > env.assets.graph.makespan_s  # the flights dominate: the case this test is for
    trunc = {}
    while env.agents:
        _, _, _, trunc, info = env.step({})
        assert not any(trunc.values()), f"truncated at {env.sim.time:.1f} s of a {env.time_limit:.1f} s limit"
    m = next(iter(info.values()))["metrics"]
    assert m["chunks_done"] == 2 and m["crashes"] == 0
