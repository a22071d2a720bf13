"""The batched vector env: make_vec, spaces, SAME_STEP autoreset, seeds, render, and each sub-env's
trajectory against the single env's for the same seeds: bit for bit with a site per rotor, as the
single env has (``env.batch_rotor_wrench: sites``, which the exact tests below set), to 1e-9 with
the default collective thrust (the same wrench, rounded differently)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, VectorEnv

import aerial_print_env  # noqa: F401  (registers AerialPrint-v0)
from aerial_print_env.envs.single import AerialPrintEnv
from aerial_print_env.envs.reward import tool_axis_metrics
from aerial_print_env.envs.vector import AerialPrintVectorEnv

N, SEED = 3, 10
# float32 observations of values that differ by ~1e-13 (the lanes' offsets round positions) may
# land one float32 ulp apart: allowed on top of the 1e-9
OBS_RTOL = float(np.finfo(np.float32).eps)
EXACT = {"batch_rotor_wrench": "sites"}  # the world's rotors as the single env's: the same rounding


def make_vec(kwargs, spacing: float | None = None, **env) -> VectorEnv:
    extra = {} if spacing is None else {"env_spacing": spacing}
    return gym.make_vec("AerialPrint-v0", num_envs=N, vectorization_mode="vector_entry_point", **extra,
                        **kwargs(**env))


def test_make_vec_gives_the_batched_env(kwargs) -> None:
    venv = make_vec(kwargs)
    single = AerialPrintEnv(**kwargs())
    assert isinstance(venv, AerialPrintVectorEnv) and venv.num_envs == N
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert venv.single_observation_space == single.observation_space
    assert venv.single_action_space == single.action_space
    assert venv.observation_space.shape == (N, *single.observation_space.shape)
    obs, info = venv.reset(seed=3)
    assert obs.shape == venv.observation_space.shape and obs.dtype == np.float32
    assert info["_chunk"].all()
    # the UAVs share one place in the world by default (nothing couples them), or fly a grid apart
    world = venv.world
    assert all(np.allclose(world.uav_position(i), world.uav_position(0)) for i in range(N))
    spaced = make_vec(kwargs, spacing=100.0)
    spaced.reset(seed=3)
    w = spaced.unwrapped.world if hasattr(spaced, "unwrapped") else spaced.world
    gaps = [np.linalg.norm(w.uav_position(i)[:2] - w.uav_position(j)[:2]) for i in range(N) for j in range(i)]
    assert min(gaps) >= 100.0 - 1e-9


def _run(kwargs, scenario: str, steps: int, spacing: float | None = None, seen: dict | None = None,
         idle: int | None = None, tol: float = 1e-9, layout: str | None = None,
         **env) -> tuple[float, float, int, float]:
    """Step the batched env and N single envs with the same seeds and actions (``env``: more env
    settings); the largest observation difference beyond the allowance, the largest difference of
    the float64 state and rewards, the number of episode ends, and the largest observation difference
    (the tool-axis sums and force readings are checked on the way, to ``tol``; ``layout``: the world's
    rotor wrench it must have)."""
    kw = kwargs(**{"max_episode_s": 0.6, "start": "segment", **env})
    venv = AerialPrintVectorEnv(N, **({} if spacing is None else {"env_spacing": spacing}), scenario=scenario,
                                idle_simulators=idle, **kw)
    singles = [AerialPrintEnv(scenario=scenario, **kw) for _ in range(N)]
    acts = np.random.default_rng(1).uniform(-0.3, 0.3, (steps, N, 6)).astype(np.float32)
    axis_log: dict = {}  # each env's tool-axis sums at each episode end, read where it scores the episode
    for kind, envs in (("lane", venv.envs), ("single", singles)):
        for i, e in enumerate(envs):
            e.metrics = _logging_metrics(e, axis_log.setdefault((kind, i), []))
    vo, _ = venv.reset(seed=SEED)
    so = [e.reset(seed=SEED + i)[0] for i, e in enumerate(singles)]
    if layout is not None:  # the world is built as asked (by default: the collective thrust)
        assert venv.world.rotor_wrench == layout
        assert (venv.world.index.thrust >= 0).all() == (layout == "collective")
    np.testing.assert_array_equal(vo, np.stack(so))
    obs_excess, state_diff, ends, obs_diff = -1.0, 0.0, 0, 0.0
    for t in range(steps):
        vo, vr, vte, vtr, vi = venv.step(acts[t])
        for i, e in enumerate(singles):
            o, r, te, tr, info = e.step(acts[t, i])
            assert (bool(vte[i]), bool(vtr[i])) == (te, tr), f"step {t}, env {i}"
            state_diff = max(state_diff, abs(float(vr[i]) - r))
            if te or tr:
                ends += 1
                assert vi["_final_obs"][i]
                obs_excess = max(obs_excess, _excess(vi["final_obs"][i], o))
                assert vi["final_info"]["metrics"]["beads"][i] == info["metrics"]["beads"]
                o, info = e.reset()
            else:
                venv.world.sync(i)  # a lane's simulator holds the flown state once synced
                lane = venv.envs[i].sim
                for name in ("pos", "vel", "nozzle", "omega"):
                    state_diff = max(state_diff, float(np.abs(getattr(lane, name) - getattr(e.sim, name)).max()))
                state_diff = max(state_diff, float(np.abs(lane.measured.nozzle - e.sim.measured.nozzle).max()))
                assert tool_axis_metrics(lane) == pytest.approx(tool_axis_metrics(e.sim), rel=tol, abs=tol), \
                    f"step {t}, env {i}"
                # the force sensor's reading of the step, the lane's simulator's own once synced
                np.testing.assert_allclose(lane.external_acceleration(), e.sim.external_acceleration(),
                                           rtol=tol, atol=1e-12, err_msg=f"step {t}, env {i}")
            assert vi["chunk"][i] == info["chunk"] and vi["phase"][i] == info["phase"]
            if seen is not None:  # which lanes flew each simulator, and how many the env holds
                seen.setdefault(id(venv.envs[i].sim), set()).add(i)
                seen["kept"] = max(seen.get("kept", 0), venv.simulators_kept)
            obs_excess = max(obs_excess, _excess(vo[i], o))
            obs_diff = max(obs_diff, float(np.abs(vo[i] - o).max()))
    for i in range(N):  # the sums each lane's episodes ended with are the single env's
        lane, single = axis_log["lane", i], axis_log["single", i]
        same = all(a == pytest.approx(b, rel=tol, abs=tol) for a, b in zip(lane, single))
        assert len(lane) == len(single) and same, f"env {i}: {lane} != {single}"
    return obs_excess, state_diff, ends, obs_diff


def _logging_metrics(env: AerialPrintEnv, log: list):
    """``env.metrics`` that also appends the episode's tool-axis sums to ``log`` (called as its episode ends)."""
    metrics = env.metrics

    def wrapped() -> dict:
        log.append(tool_axis_metrics(env.sim))
        return metrics()

    return wrapped


def _excess(a: np.ndarray, b: np.ndarray) -> float:
    """How far |a - b| exceeds 1e-9 + one float32 ulp of b (<= 0: within)."""
    return float(np.max(np.abs(a.astype(np.float64) - b) - OBS_RTOL * np.abs(b))) - 1e-9


@pytest.mark.parametrize("scenario", ["nominal", "noisy", "disturbed", "windy"])
def test_each_sub_env_is_the_single_env(kwargs, scenario: str) -> None:
    """With a site per rotor (``sites``) at the default spacing (every lane at the origin) each sub-env
    is the single env bit for bit."""
    _, state_diff, ends, obs_diff = _run(kwargs, scenario, 150, **EXACT)
    assert ends >= N  # every sub-env went through at least one autoreset
    assert state_diff == 0.0 and obs_diff == 0.0


@pytest.mark.parametrize("scenario", ["nominal", "noisy", "disturbed"])
def test_the_collective_thrust_flies_the_single_env_to_1e_9(kwargs, scenario: str) -> None:
    """The default world hands MuJoCo each UAV's summed thrust and its rotors' torques: the single
    env's wrench rounded differently, so each sub-env is the single env to 1e-9 (states, rewards,
    tool-axis sums, force readings; observations within one float32 step more), across autoresets."""
    obs_excess, state_diff, ends, _ = _run(kwargs, scenario, 150, layout="collective")
    assert ends >= N and obs_excess <= 0.0 and state_diff <= 1e-9


def test_the_collective_thrust_in_windy_stays_within_1e_7(kwargs) -> None:
    """In ``windy`` the controller's rotor allocation (a rotor at its limit) turns a rounding-level
    difference into ~1e-9 of thrust at some steps, as a lane spacing does: each sub-env stays the
    single env's to 1e-7 (``sites`` gives it bit for bit, above)."""
    obs_excess, state_diff, ends, _ = _run(kwargs, "windy", 150, tol=1e-7, layout="collective")
    assert ends >= N and state_diff <= 1e-7 and obs_excess <= 1e-7  # observations: to 1e-7 and a float32 step


@pytest.mark.parametrize("scenario", ["disturbed", "noisy"])
def test_memory_fields_are_the_single_envs(kwargs, scenario: str) -> None:
    """The observation's memory (filtered nozzle error from the commanded reference, previous action,
    the last tick's external force, in ``noisy`` with each lane's own force-sensor error), folded for
    all lanes at once, is each single env's, bit for bit."""
    _, state_diff, ends, obs_diff = _run(kwargs, scenario, 60, error_filter_s=0.2, observe_previous_action=True,
                                         error_filter_reference="commanded", observe_disturbance=True, **EXACT)
    assert ends >= N and state_diff == 0.0 and obs_diff == 0.0


def test_action_shaping_is_the_single_envs(kwargs) -> None:
    """The residual's low-pass and the action-rate term, kept for all lanes at once (the sub-envs
    view its rows), give each single env's trajectory and rewards bit for bit, across autoresets."""
    _, state_diff, ends, obs_diff = _run(kwargs, "disturbed", 60, residual_filter_s=0.3, reward_action_rate=0.5,
                                         error_filter_s=0.2, observe_previous_action=True,
                                         error_filter_reference="commanded", **EXACT)
    assert ends >= N and state_diff == 0.0 and obs_diff == 0.0


@pytest.mark.parametrize("scenario", ["disturbed", "noisy"])
def test_the_per_tick_force_feed_forward_is_the_single_envs(kwargs, scenario: str) -> None:
    """The force fed forward from each tick to the next (``residual_base: force_observer_tick``), each
    lane's reading with its own sensor's error in ``noisy``, kept across autoresets, flies each single
    env's trajectory bit for bit (and the observation's step mean is the mean of the same noise)."""
    _, state_diff, ends, obs_diff = _run(kwargs, scenario, 60, error_filter_s=0.2, observe_previous_action=True,
                                         error_filter_reference="setpoint", observe_disturbance=True,
                                         residual_base="force_observer_tick", **EXACT)
    assert ends >= N and state_diff == 0.0 and obs_diff == 0.0


def test_spaced_lanes_are_the_single_env_to_1e_9(kwargs) -> None:
    """Lanes on a 100 m grid, a site per rotor: the offsets round the positions differently, within 1e-9
    (observations within one float32 step)."""
    obs_excess, state_diff, ends, _ = _run(kwargs, "disturbed", 150, spacing=100.0, **EXACT)
    assert ends >= N and obs_excess <= 0.0 and state_diff <= 1e-9


def test_seeds_actions_and_render(kwargs) -> None:
    venv = AerialPrintVectorEnv(N, render_mode="rgb_array", render_env=2, **kwargs(render_width=96, render_height=64))
    obs_a, _ = venv.reset(seed=[5, 6, 7])
    obs_b, _ = venv.reset(seed=5)
    np.testing.assert_array_equal(obs_a, obs_b)
    with pytest.raises(ValueError, match="one seed per sub-env"):
        venv.reset(seed=[1, 2])
    with pytest.raises(ValueError, match=r"shape \(3, 6\)"):
        venv.step(np.zeros((2, 6)))
    bad = np.zeros((N, 6))
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        venv.step(bad)
    with pytest.raises(ValueError, match="render_env"):
        AerialPrintVectorEnv(2, render_env=2, **kwargs())
    img = venv.render()
    assert img.shape == (64, 96, 3) and img.std() > 0
    assert venv.envs[0].render() is None  # only the chosen sub-env renders



@pytest.mark.parametrize("idle", [None, 1])
def test_lanes_share_idle_simulators_and_still_fly_the_single_env(kwargs, idle: int | None) -> None:
    """A lane takes the idle simulator another lane shelved, and each sub-env is still the single env
    bit for bit, its tool-axis sums too. Episodes of 1.5 s end at different steps (some at the end
    of their print), so a lane takes a simulator whose former lane is mid-episode: its reset must
    not touch that lane's rows of the world. Uncapped, no lane keeps a simulator per chunk of its
    own (at most lanes x chunks, fewer as lanes share: tests/envs/test_sim_shelf.py); with one idle
    simulator per chunk, at most lanes + chunks."""
    seen: dict = {}
    _, state_diff, ends, obs_diff = _run(kwargs, "disturbed", 400, seen=seen, idle=idle, max_episode_s=1.5, **EXACT)
    chunks = len(AerialPrintEnv(**kwargs()).chunk_ids)
    assert ends >= 2 * N and state_diff == 0.0 and obs_diff == 0.0
    assert any(len(lanes) > 1 for key, lanes in seen.items() if key != "kept")
    assert seen["kept"] <= (N * chunks if idle is None else N + chunks)


@pytest.mark.parametrize("idle", [-1, 1.5, "2", True])
def test_a_bad_idle_simulators_is_refused_by_name(kwargs, idle) -> None:
    with pytest.raises(ValueError, match=r"idle_simulators must be None .* got " + repr(idle).replace(".", r"\.")):
        AerialPrintVectorEnv(2, idle_simulators=idle, **kwargs())


def test_seeds_of_the_wrong_kind_are_refused_by_name(kwargs) -> None:
    venv = AerialPrintVectorEnv(2, **kwargs())
    with pytest.raises(TypeError, match="seed must be None, an integer or one seed per sub-env, got 1.5"):
        venv.reset(seed=1.5)
    with pytest.raises(TypeError, match="each sub-env's seed must be None or an integer, got 'a'"):
        venv.reset(seed=[1, "a"])
    a, _ = venv.reset(seed=np.array([3, 4]))  # an array of seeds is one seed per sub-env
    b, _ = venv.reset(seed=[3, 4])
    np.testing.assert_array_equal(a, b)


def test_every_unstable_step_of_a_world_is_seen_not_only_its_first(kwargs) -> None:
    """MuJoCo's reset of an unstable world leaves its warning counter at 1: the world clears the
    counters, so a second NaN later in the same world still ends the episodes (it went unseen)."""
    venv = AerialPrintVectorEnv(N, scenario="disturbed", **kwargs(max_episode_s=3.0, start="segment"))
    venv.reset(seed=SEED)
    zero = np.zeros((N, 6), np.float32)
    ends = []
    for t in range(30):
        if t in (5, 20):
            venv.world.data.qvel[venv.world._bv[1][0]] = np.nan
        _, _, term, trunc, info = venv.step(zero)
        if term[1]:
            ends.append((t, info["final_info"]["failure"][1]))
    assert ends == [(5, "nan_state"), (20, "nan_state")]
