"""The evaluation loop: every controller on every scenario over the same seeds, tables kept current.

After each episode the tables in the output folder are rewritten (atomically), so Ctrl-C or a
crash keeps every finished episode. Episodes may run in worker processes (``workers > 1``);
each worker keeps one environment per (scenario, controller) and builds it once.
"""

from __future__ import annotations

import os
import platform
import signal
import sys
import time
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any, Callable, Mapping

import gymnasium as gym
from tqdm.auto import tqdm

from .config import EvalConfig
from .controllers import FEED_FORWARD_ENV, PER_TICK_ENV, Actor, ControllerSpec, make_actor, with_observer_filter
from .metrics import episode_record
from .results import Results
from .scenarios import env_kwargs, scenario_name, scenario_path
from .tables import write_tables

EnvMaker = Callable[[str, ControllerSpec], gym.Env]
MetricsFn = Callable[[Mapping[str, Any]], tuple[Mapping[str, Any], int]]


def info_metrics(info: Mapping[str, Any]) -> tuple[Mapping[str, Any], int]:
    """The episode metrics and the crash count from the last step's info (``info["metrics"]``)."""
    if "metrics" not in info:
        raise KeyError(f"the final info has no 'metrics' (keys: {', '.join(sorted(map(str, info)))})")
    metrics = info["metrics"]
    return metrics, int(metrics.get("crashes", 0))


def run_episode(env: gym.Env, actor: Actor, seed: int, metrics_fn: MetricsFn = info_metrics,
                options: dict[str, Any] | None = None) -> dict[str, float]:
    """Run one episode from ``reset(seed=seed, options=options)`` to its end and return its compared
    metrics (``options={"scenario": name}`` fixes the scenario of an env that draws one per episode)."""
    obs, info = env.reset(seed=int(seed), options=options)
    while True:
        obs, _, terminated, truncated, info = env.step(actor(obs))
        if terminated or truncated:
            break
    metrics, crashes = metrics_fn(info)
    return episode_record(metrics, crashes)


def shared_env_settings(controllers: list[ControllerSpec]) -> dict[str, Any]:
    """The ``env`` settings every compared controller runs in: those saved with the policies
    (residual scales, policy rate, observation fields), which must agree, plus what the nozzle
    disturbance observer needs to see when one is compared. So that controllers are compared in
    one world: the classical ones at the policy's rate, with its residual scales."""
    from .policy import policy_env_overrides

    shared: dict[str, Any] = {}
    owner: dict[str, str] = {}
    for spec in controllers:
        if spec.policy is None:
            continue
        for key, value in policy_env_overrides(spec.policy).items():
            if key in shared and shared[key] != value:
                raise ValueError(f"policies {owner[key]!r} and {spec.policy!r} were trained with different"
                                 f" env.{key} ({shared[key]!r} and {value!r}); evaluate them separately so that"
                                 " every controller is compared in the settings of its policy")
            shared[key], owner[key] = value, str(spec.policy)
    return shared


class GymEnvMaker:
    """Builds ``gym.make(env_id, config=<scenario>, overrides={flight.ki, env: shared}, **extra)``
    (picklable). ``shared`` env settings (:func:`shared_env_settings`) go to every controller; a
    nozzle disturbance observer also gets its filtered error when ``shared`` has none (an
    observation field only: its rollouts are otherwise those of the others' world)."""

    def __init__(self, env_id: str, extra: Mapping[str, Any] | None = None,
                 shared: Mapping[str, Any] | None = None) -> None:
        self.env_id = env_id
        self.extra = dict(extra or {})
        self.shared = dict(shared or {})

    def __call__(self, scenario: str, spec: ControllerSpec) -> gym.Env:
        from ..config.schema import merge

        if self.env_id.startswith("AerialPrint"):
            import aerial_print_env.envs  # noqa: F401  (registers the envs)
        ki = spec.ki if spec.ki > 0 else None
        kwargs = env_kwargs(scenario, ki=ki, extra=self.extra)
        from .policy import classical_settings

        # a classical controller flies its own law: no observer base, no residual filter
        env_over = dict(self.shared) if spec.policy is not None else classical_settings(self.shared)
        if spec.observer:
            env_over = with_observer_filter(env_over, (kwargs.get("overrides") or {}).get("env", {}))
        if spec.feed_forward:
            env_over.update(FEED_FORWARD_ENV)
        if spec.per_tick:
            env_over.update(PER_TICK_ENV)
        if env_over and self.env_id.startswith("AerialPrint"):
            kwargs["overrides"] = merge(kwargs.get("overrides") or {}, {"env": env_over})
        return gym.make(self.env_id, **kwargs)


def env_config_of(env: gym.Env) -> Any:
    """The ``EnvConfig`` of an AerialPrint env (None for another env)."""
    cfg = getattr(env.unwrapped, "config", None)
    return getattr(cfg, "env", None)


class _Worker:
    """Per-process cache of environments and actors, one per (scenario, controller)."""

    envs: dict[tuple[str, str], tuple[gym.Env, Actor]] = {}

    @classmethod
    def run(cls, maker: EnvMaker, metrics_fn: MetricsFn, scenario: str, spec: ControllerSpec,
            seed: int) -> dict[str, float]:
        key = (scenario, spec.name)
        if key not in cls.envs:
            env = maker(scenario, spec)
            cls.envs[key] = (env, make_actor(spec, env.action_space, env_config_of(env), env.observation_space))
        env, actor = cls.envs[key]
        return run_episode(env, actor, seed, metrics_fn)

    @classmethod
    def close_all(cls) -> None:
        for env, _ in cls.envs.values():
            env.close()
        cls.envs.clear()


def _worker_init() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import torch

    torch.set_num_threads(1)


def _run_job(maker: EnvMaker, metrics_fn: MetricsFn, scenario: str, spec: ControllerSpec,
             seed: int) -> dict[str, float]:
    return _Worker.run(maker, metrics_fn, scenario, spec, seed)


def evaluation_meta(cfg: EvalConfig, controllers: list[ControllerSpec]) -> dict[str, Any]:
    """What the run was: command, protocol, controllers, versions, time."""
    import mujoco
    import stable_baselines3

    from .. import __version__

    return {
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
        "env_id": cfg.env_id,
        "env_kwargs": dict(cfg.env_kwargs),
        "seeds": list(cfg.seeds),
        "controllers": [{"name": c.name, "ki": c.ki, "policy": c.policy, "observer": c.observer,
                         "feed_forward": c.feed_forward, "per_tick": c.per_tick}
                        for c in controllers],
        "shared_env_settings": shared_env_settings(controllers),
        "versions": {"aerial_print_env": __version__, "mujoco": mujoco.__version__,
                     "stable_baselines3": stable_baselines3.__version__, "python": platform.python_version()},
        "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def evaluate(
    controllers: list[ControllerSpec],
    cfg: EvalConfig,
    out_dir: str | Path,
    maker: EnvMaker | None = None,
    metrics_fn: MetricsFn = info_metrics,
    progress: bool = True,
) -> Results:
    """Evaluate ``controllers`` on every scenario and seed of ``cfg``; tables written to ``out_dir``."""
    names = [c.name for c in controllers]
    if len(set(names)) != len(names):
        raise ValueError(f"controller names must be unique, got {names}")
    for s in cfg.scenarios:  # every scenario named before the first episode runs: an unknown one fails now
        scenario_path(s)
    maker = maker or GymEnvMaker(cfg.env_id, cfg.env_kwargs, shared_env_settings(controllers))
    results = Results(meta=evaluation_meta(cfg, controllers))
    jobs = [(s, c, seed) for s in cfg.scenarios for c in controllers for seed in cfg.seeds]
    for s, c, _ in jobs:
        results.declare(c.name, scenario_name(s))
    bar = tqdm(total=len(jobs), unit="episode", desc="evaluating", disable=not progress, dynamic_ncols=True)
    t0 = time.perf_counter()

    def record(scenario: str, spec: ControllerSpec, seed: int, rec: Mapping[str, float]) -> None:
        results.add(spec.name, scenario_name(scenario), seed, rec)
        results.meta["wall_time_s"] = round(time.perf_counter() - t0, 3)
        write_tables(results, out_dir, reference=names[0])
        bar.set_postfix(last=f"{spec.name}/{scenario_name(scenario)}: rms {rec['rms_mm']:.2f} mm", refresh=False)
        bar.update()

    try:
        if cfg.workers <= 1:
            try:
                for scenario, spec, seed in jobs:
                    record(scenario, spec, seed, _Worker.run(maker, metrics_fn, scenario, spec, seed))
            finally:
                _Worker.close_all()  # an env built for this run never serves another
        else:
            _run_parallel(jobs, cfg.workers, maker, metrics_fn, record)
    except KeyboardInterrupt:
        results.meta["interrupted"] = True
        if results.filled():
            write_tables(results, out_dir, reference=names[0])
        raise
    finally:
        bar.close()
    results.meta["interrupted"] = False
    write_tables(results, out_dir, reference=names[0])
    return results


def _run_parallel(jobs: list, workers: int, maker: EnvMaker, metrics_fn: MetricsFn,
                  record: Callable[..., None]) -> None:
    """Run the jobs in a process pool, recording results in the order they finish."""
    with ProcessPoolExecutor(max_workers=workers, initializer=_worker_init) as pool:
        pending: dict[Future, tuple] = {
            pool.submit(_run_job, maker, metrics_fn, s, c, seed): (s, c, seed) for s, c, seed in jobs
        }
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    s, c, seed = pending.pop(fut)
                    record(s, c, seed, fut.result())
        except BaseException:
            for fut in pending:
                fut.cancel()
            raise
