"""The step reward measures the print: scripted agents that spoil it score less than the zero action."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import aerial_print_env  # noqa: F401  (registers AerialPrint-v0)
from aerial_print_env.envs.reward import REWARD_TERMS
from aerial_print_env.sim.references import BODY_ACC

SEEDS = (3, 4, 5)


def episode(env: gym.Env, agent, seed: int) -> tuple[float, dict]:
    env.reset(seed=seed)
    total, terms = 0.0, {k: 0.0 for k in REWARD_TERMS}
    while True:
        _, r, term, trunc, info = env.step(agent(env))
        total += r
        assert r == pytest.approx(sum(info["reward_" + k] for k in REWARD_TERMS), abs=1e-9)
        for k in REWARD_TERMS:
            terms[k] += info["reward_" + k]
        if term or trunc:
            return total, terms


def zero(env: gym.Env) -> np.ndarray:
    return np.zeros(6, np.float32)


def held_up(env: gym.Env) -> np.ndarray:
    return np.array([0, 0, 0, 0, 0, 1], np.float32)  # the setpoint the full offset above the reference


def pushed_sideways(env: gym.Env) -> np.ndarray:
    return np.array([0, 0, 0, 1, 0, 0], np.float32)


def against_the_path(env: gym.Env) -> np.ndarray:
    """The full acceleration residual against the direction of the reference's acceleration."""
    acc = env.unwrapped.sim.reference_rows()[0, BODY_ACC]
    norm = float(np.linalg.norm(acc))
    out = np.zeros(6, np.float32)
    if norm > 1e-3:
        out[:3] = -acc / norm
    return out


@pytest.mark.parametrize("scenario", ["nominal", "disturbed"])
def test_spoiling_the_print_always_scores_less_than_the_zero_action(kwargs, scenario: str) -> None:
    env = gym.make("AerialPrint-v0", scenario=scenario,
                   **kwargs(start="segment", max_episode_s=3.0))
    for seed in SEEDS:
        base, base_terms = episode(env, zero, seed)
        assert base_terms["progress"] > 0 and base_terms["tracking"] < 0
        for agent in (held_up, pushed_sideways, against_the_path):
            spoilt, terms = episode(env, agent, seed)
            assert spoilt < base, (agent.__name__, seed, spoilt, base, terms, base_terms)


def test_a_step_without_beads_is_not_free(kwargs) -> None:
    """While the reference extrudes, a nozzle far from it pays every step, beads or not."""
    env = gym.make("AerialPrint-v0", **kwargs(start="segment", max_episode_s=1.0))
    env.reset(seed=5)
    paid = []
    for _ in range(10):
        _, r, term, trunc, info = env.step(held_up(env))
        paid.append(info["reward_tracking"])
        if term or trunc:
            break
    assert max(paid[3:]) < 0


def test_the_compiled_tracking_term_equals_the_numpy_formula() -> None:
    """``tracking_term`` against the numpy expression it replaced, to the bit, with the cases it
    must leave at 0: no advance, a chunk change, an unknown start, a wreck, a non-finite nozzle."""
    from aerial_print_env.envs.reward import tracking_term
    from aerial_print_env.sim.references import NOZZLE, WIDTH

    rng = np.random.default_rng(0)
    n, w, k = 400, 0.01, 0.7
    s_before = rng.uniform(-0.1, 1.0, n)
    s_now = s_before + rng.normal(0.01, 0.02, n)
    chunk_before = rng.integers(0, 3, n)
    chunk_now = np.where(rng.random(n) < 0.1, chunk_before + 1, chunk_before)
    rows = rng.normal(size=(n, WIDTH))
    nozzle = rows[:, NOZZLE] + rng.normal(0.0, 0.01, (n, 3))
    nozzle[rng.random(n) < 0.05, 1] = np.nan
    alive = rng.random(n) < 0.9
    fast = np.empty(n)
    tracking_term(s_now, s_before, chunk_now, chunk_before, alive, nozzle, rows, NOZZLE.start, -k, w, fast)
    advance = s_now - s_before
    moving = (advance > 0) & (chunk_now == chunk_before) & (s_before >= 0) & alive
    diff = nozzle - rows[:, NOZZLE]
    err = np.sqrt(np.einsum("ij,ij->i", diff, diff))
    with np.errstate(invalid="ignore"):
        slow = np.where(moving & np.isfinite(err), -k * (advance / w) * (err / w), 0.0)
    np.testing.assert_array_equal(fast, slow)
    assert (fast != 0).sum() > n // 4 and (fast == 0).sum() > n // 10
