"""The training target, measured while training: bead RMS deviation of the policy against plain SE(3).

Every ``freq`` environment steps the current policy (deterministic, with the current
normalisation statistics) prints the same held-out episodes that the zero residual printed at the
start; the ratio of mean RMS deviations, and the coverage change, go to the logger
(``target/rms_ratio``, ``target/rms_mm``, ``target/coverage_change``) and to ``target.csv``, and
the wall time at which the ratio first reaches ``goal`` (0.8: 20% lower) is kept. The zero residual
is the env's own base law: plain SE(3), or ``se3_dob`` with ``env.residual_base: observer``. With
``scenario`` set, every check episode flies that scenario (``reset(options={"scenario": ...})``), so
a policy trained over a mix of worlds is measured where the issue's target lies.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from ..evaluation.runner import info_metrics, run_episode


#: target.csv's columns: the steps (exact, a checkpoint's name), the check's figures (6 digits), whether it
#: checked the final policy (``policy.zip``) rather than a checkpoint
COLUMNS = ("timesteps", "wall_s", "rms_mm", "baseline_rms_mm", "rms_ratio", "coverage", "baseline_coverage",
           "crashes", "final")

class TargetCallback(BaseCallback):
    """Periodically compare the policy's bead RMS deviation with the zero residual's on fixed seeds."""

    def __init__(self, env_factory: Callable[[], Any], seeds: Sequence[int], freq: int, csv_path: str | Path,
                 goal: float = 0.8, metrics_fn: Callable = info_metrics, scenario: str = "") -> None:
        super().__init__()
        if not seeds:
            raise ValueError("the target evaluation needs at least one seed")
        self.env_factory = env_factory
        self.seeds = [int(s) for s in seeds]
        self.freq = int(freq)
        self.csv_path = Path(csv_path)
        self.goal = float(goal)
        self.metrics_fn = metrics_fn
        self.options = {"scenario": scenario} if scenario else None
        self.env: Any = None
        self.baseline: dict[str, float] = {}
        self.history: list[dict[str, float]] = []
        self.time_to_goal_s: float | None = None
        self.steps_to_goal: int | None = None
        self._t0 = 0.0
        self._next = 0

    def _run(self, actor: Callable[[np.ndarray], np.ndarray]) -> dict[str, float]:
        recs = [run_episode(self.env, actor, s, self.metrics_fn, self.options) for s in self.seeds]
        return {k: float(np.mean([r[k] for r in recs])) for k in ("rms_mm", "coverage", "crashes")}

    def _policy_actor(self) -> Callable[[np.ndarray], np.ndarray]:
        venv = self.model.get_vec_normalize_env()

        def act(obs: np.ndarray) -> np.ndarray:
            o = venv.normalize_obs(obs[None]) if venv is not None else obs[None]
            return self.model.predict(o, deterministic=True)[0][0]

        return act

    @property
    def started(self) -> float:
        """The ``time.perf_counter()`` at which the check's clock (``wall_s``) started; 0 before."""
        return self._t0

    def _on_training_start(self) -> None:
        self.env = self.env_factory()
        zero = np.zeros(self.env.action_space.shape, dtype=self.env.action_space.dtype)
        self.baseline = self._run(lambda obs: zero)
        self._t0 = time.perf_counter()
        self._next = self.freq
        self.csv_path.parent.mkdir(parents=True, exist_ok=True)
        with self.csv_path.open("w", newline="") as fh:
            csv.writer(fh).writerow(COLUMNS)

    def evaluate_now(self, final: bool = False) -> dict[str, float]:
        """Evaluate the current policy and log the comparison; ``final``: the policy the run saves as
        ``policy.zip`` (after the last update), not a checkpoint's."""
        cur = self._run(self._policy_actor())
        ratio = cur["rms_mm"] / self.baseline["rms_mm"] if self.baseline["rms_mm"] > 0 else float("nan")
        row = {"timesteps": float(self.num_timesteps), "wall_s": time.perf_counter() - self._t0,
               "rms_mm": cur["rms_mm"], "baseline_rms_mm": self.baseline["rms_mm"], "rms_ratio": ratio,
               "coverage": cur["coverage"], "baseline_coverage": self.baseline["coverage"],
               "crashes": cur["crashes"], "final": float(final)}
        self.history.append(row)
        with self.csv_path.open("a", newline="") as fh:  # steps exact (a checkpoint's name), the rest to 6 digits
            csv.writer(fh).writerow([str(self.num_timesteps)] + [f"{row[k]:.6g}" for k in COLUMNS[1:-1]]
                                    + [str(int(final))])
        self.logger.record("target/rms_mm", cur["rms_mm"])
        self.logger.record("target/rms_ratio", ratio)
        self.logger.record("target/coverage_change", cur["coverage"] - self.baseline["coverage"])
        if (self.time_to_goal_s is None and ratio <= self.goal
                and cur["coverage"] >= self.baseline["coverage"] - 1e-9):
            self.time_to_goal_s = row["wall_s"]
            self.steps_to_goal = self.num_timesteps
        return row

    def _on_step(self) -> bool:
        if self.freq > 0 and self.num_timesteps >= self._next:
            self._next += self.freq
            self.evaluate_now()
        return True

    def close(self) -> None:
        """Close the evaluation env (after any final :meth:`evaluate_now`)."""
        if self.env is not None:
            self.env.close()
            self.env = None
