"""Training callbacks of our own: a tqdm progress bar and a wall-clock budget.

SB3's ``ProgressBarCallback`` needs ``rich``, which is not a dependency; this one needs only tqdm.
"""

from __future__ import annotations

import time

from stable_baselines3.common.callbacks import BaseCallback
from tqdm.auto import tqdm


class TqdmCallback(BaseCallback):
    """A tqdm bar over environment steps, showing the latest mean episode return."""

    def __init__(self, total_timesteps: int, disable: bool = False) -> None:
        super().__init__()
        self.total = int(total_timesteps)
        self.disable = disable
        self.bar: tqdm | None = None

    def _on_training_start(self) -> None:
        self.bar = tqdm(total=self.total, initial=0, unit="step", desc="training", disable=self.disable,
                        dynamic_ncols=True, smoothing=0.05)

    def _on_step(self) -> bool:
        assert self.bar is not None
        self.bar.update(self.training_env.num_envs)
        buf = getattr(self.model, "ep_info_buffer", None)
        if buf and self.n_calls % 50 == 0:
            self.bar.set_postfix(ep_return=f"{sum(e['r'] for e in buf) / len(buf):.3g}", refresh=False)
        return True

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.close()


class WallClockLimit(BaseCallback):
    """Stop training once ``limit_s`` seconds of wall time have passed (0: never)."""

    def __init__(self, limit_s: float) -> None:
        super().__init__()
        self.limit_s = float(limit_s)
        self.start = 0.0
        self.stopped_early = False

    def _on_training_start(self) -> None:
        self.start = time.perf_counter()

    def _on_step(self) -> bool:
        if self.limit_s > 0 and time.perf_counter() - self.start > self.limit_s:
            self.stopped_early = True
            return False
        return True


class SaveStatsOnBest(BaseCallback):
    """Beside EvalCallback's ``best_model.zip``, save the VecNormalize statistics it was evaluated with."""

    def __init__(self, path: str) -> None:
        super().__init__()
        self.path = path

    def _on_step(self) -> bool:
        venv = self.model.get_vec_normalize_env()
        if venv is not None:
            venv.save(self.path)
        return True
