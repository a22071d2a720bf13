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
