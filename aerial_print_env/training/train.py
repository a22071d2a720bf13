"""Train a residual policy with stable-baselines3 from a :class:`TrainConfig`.

The run folder gets ``config.yaml`` (the resolved config), ``policy.zip`` with
``policy.vecnormalize.pkl`` (the final policy, or the latest one after Ctrl-C or the wall-clock
limit), ``best/`` (best periodic evaluation), ``checkpoints/``, ``progress.csv`` and, when
tensorboard is installed, ``tb/`` logs. Training envs are seeded ``seed, seed+1, ...``; the
periodic evaluation uses seeds from ``eval_seed`` on, so neither overlaps the evaluation seeds
of ``baselines/evaluate.py`` (which start at 1000) for the default configs.
"""

from __future__ import annotations

import json
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import yaml

from ..config import ConfigError
from ..config.schema import to_mapping
from .callbacks import SaveStatsOnBest, TqdmCallback, WallClockLimit
from .config import TrainConfig
from ..evaluation.policy import save_policy
from .signals import QuietWorker, interruptible

EnvFactory = Callable[[], gym.Env]


@dataclass(frozen=True)
class TrainResult:
    """What a training run produced and how it ended."""

    run_dir: Path
    policy_path: Path
    timesteps: int
    wall_time_s: float
    steps_per_s: float
    interrupted: bool
    stopped_by_time_limit: bool
    last_eval_mean_reward: float | None
    last_train_mean_return: float | None
    final_rms_ratio: float | None = None
    time_to_target_s: float | None = None
    steps_to_target: int | None = None
    #: seconds from the call to the start of the target clock (envs and model built, the base's
    #: held-out check flown): what a fresh start adds to ``time_to_target_s``
    setup_s: float | None = None


def tensorboard_available() -> bool:
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return False
    return True


def default_env_factory(cfg: TrainConfig, extra_kwargs: dict[str, Any] | None = None) -> EnvFactory:
    """``gym.make(cfg.env_id, ...)`` with the scenario's kwargs (none when ``cfg.scenario`` is empty)."""
    kwargs: dict[str, Any] = {}
    if cfg.scenario:
        import aerial_print_env.envs  # noqa: F401  (registers AerialPrint-v0)
        from ..evaluation.scenarios import env_kwargs

        kwargs = env_kwargs(cfg.scenario, extra=dict(cfg.env_kwargs))
    else:
        kwargs = dict(cfg.env_kwargs)
    kwargs.update(extra_kwargs or {})
    return _GymMaker(cfg.env_id, kwargs)


class _GymMaker:
    """A picklable ``gym.make`` closure for subprocess workers."""

    def __init__(self, env_id: str, kwargs: dict[str, Any]) -> None:
        self.env_id, self.kwargs = env_id, kwargs

    def __call__(self) -> gym.Env:
        if self.env_id.startswith("AerialPrint"):
            import aerial_print_env.envs  # noqa: F401
        return gym.make(self.env_id, **self.kwargs)


def _monitored(factory: EnvFactory) -> EnvFactory:
    from stable_baselines3.common.monitor import Monitor

    class _Maker:
        def __call__(self) -> gym.Env:
            return Monitor(factory())

    return _Maker()


def make_vec_env(factory: EnvFactory, n_envs: int, seed: int, subproc: bool) -> Any:
    """A seeded VecEnv of ``n_envs`` monitored copies; subprocess workers ignore Ctrl-C."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [QuietWorker(_monitored(factory), in_subprocess=subproc) for _ in range(n_envs)]
    venv = SubprocVecEnv(fns) if subproc and n_envs > 1 else DummyVecEnv(fns)
    venv.seed(seed)
    return venv


def _pass_through(venv: Any) -> Any:
    """``venv`` under one VecEnv wrapper that changes nothing (its episodes are monitored already)."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class PassThrough(VecEnvWrapper):
        def reset(self) -> Any:
            return self.venv.reset()

        def step_wait(self) -> Any:
            return self.venv.step_wait()

    return PassThrough(venv)


def _build_model(cfg: TrainConfig, venv: Any) -> Any:
    import torch
    from stable_baselines3 import PPO, SAC

    act = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[cfg.activation]
    common = dict(seed=cfg.seed, device=cfg.device, verbose=cfg.verbose)
    if cfg.algo == "ppo":
        p = cfg.ppo
        lr: Any = p.learning_rate
        if p.lr_schedule == "linear":  # the step size shrinks to 0 with the budget: no late drift of the mean
            from stable_baselines3.common.utils import LinearSchedule

            lr = LinearSchedule(p.learning_rate, 0.0, 1.0)
        model = PPO(
            "MlpPolicy", venv, learning_rate=lr, n_steps=p.n_steps, batch_size=p.batch_size,
            n_epochs=p.n_epochs, gamma=p.gamma, gae_lambda=p.gae_lambda, clip_range=p.clip_range,
            ent_coef=p.ent_coef, vf_coef=p.vf_coef, max_grad_norm=p.max_grad_norm,
            target_kl=p.target_kl or None,
            policy_kwargs=dict(net_arch=dict(pi=list(cfg.net_arch), vf=list(cfg.net_arch)),
                               activation_fn=act, log_std_init=p.log_std_init),
            **common,
        )
        if p.zero_init_mean:
            zero_action_mean(model)
        return model
    s = cfg.sac
    model = SAC(
        "MlpPolicy", venv, learning_rate=s.learning_rate, buffer_size=s.buffer_size,
        learning_starts=s.learning_starts, batch_size=s.batch_size, tau=s.tau, gamma=s.gamma,
        train_freq=s.train_freq, gradient_steps=s.gradient_steps, ent_coef=s.ent_coef,
        policy_kwargs=dict(net_arch=list(cfg.net_arch), activation_fn=act, log_std_init=s.log_std_init),
        **common,
    )
    if s.zero_init_mean:
        zero_action_mean_sac(model, s.log_std_init)
    return model


def residual_scales(cfg: TrainConfig) -> dict[str, float | int | bool]:
    """The residual scales and observation settings of the training envs (saved with the policy);
    {} for a non-AerialPrint env."""
    if not cfg.env_id.startswith("AerialPrint"):
        return {}
    from ..envs.common import resolve_config
    from ..envs.single import ENV_KEYWORDS
    from ..evaluation.policy import POLICY_ENV_KEYS

    kwargs = default_env_factory(cfg).kwargs if cfg.scenario else dict(cfg.env_kwargs)
    env_cfg = resolve_config(kwargs, ENV_KEYWORDS)[0].env  # the env's own non-config keywords (plan=...) set aside
    return {k: getattr(env_cfg, k) for k in POLICY_ENV_KEYS}


def zero_action_mean(model: Any) -> None:
    """Zero the last layer of a PPO policy's mean, so its deterministic action starts at the zero residual."""
    import torch

    with torch.no_grad():
        model.policy.action_net.weight.zero_()
        model.policy.action_net.bias.zero_()


def zero_action_mean_sac(model: Any, log_std: float) -> None:
    """Zero a SAC actor's mean layer (deterministic action = the zero residual) and start its log std at ``log_std``.

    Without this the random initial actor flies a random residual, and the critic first learns
    how bad that is before the policy comes back to the classical controller."""
    import torch

    actor = model.policy.actor
    with torch.no_grad():
        actor.mu.weight.zero_()
        actor.mu.bias.zero_()
        if isinstance(actor.log_std, torch.nn.Linear):
            actor.log_std.weight.zero_()
            actor.log_std.bias.fill_(float(log_std))


def _callbacks(cfg: TrainConfig, run_dir: Path, eval_env: Any | None, n_envs: int, progress: bool) -> tuple[list, Any]:
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback

    limit = WallClockLimit(cfg.time_limit_s)
    cbs: list[Any] = [TqdmCallback(cfg.total_timesteps, disable=not progress), limit]
    if cfg.checkpoint_freq > 0:
        from ..evaluation.policy import CHECKPOINT_PREFIX

        cbs.append(CheckpointCallback(max(cfg.checkpoint_freq // n_envs, 1), str(run_dir / "checkpoints"),
                                      name_prefix=CHECKPOINT_PREFIX, save_vecnormalize=True))
    if eval_env is not None:
        on_best = SaveStatsOnBest(str(run_dir / "best" / "best_model.vecnormalize.pkl"))
        cbs.append(EvalCallback(eval_env, n_eval_episodes=cfg.n_eval_episodes,
                                eval_freq=max(cfg.eval_freq // n_envs, 1), log_path=str(run_dir / "eval"),
                                best_model_save_path=str(run_dir / "best"), deterministic=True, verbose=0,
                                callback_on_new_best=on_best))
    return cbs, limit


def train(
    cfg: TrainConfig,
    run_dir: str | Path,
    env_factory: EnvFactory | None = None,
    progress: bool = True,
) -> TrainResult:
    """Run one training; Ctrl-C or the wall-clock limit end it early and the latest policy is saved."""
    entered = time.perf_counter()
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(cfg.torch_threads)
    run = Path(run_dir)
    run.mkdir(parents=True, exist_ok=True)
    (run / "config.yaml").write_text(yaml.safe_dump(to_mapping(cfg), sort_keys=False))

    use_tb = cfg.tensorboard and tensorboard_available()
    if cfg.tensorboard and not use_tb:
        warnings.warn("tensorboard is not installed: no TensorBoard logs (pip install tensorboard)", stacklevel=2)

    if cfg.multi_agent:
        from .marl import make_shared_vec_env

        venv = make_shared_vec_env(cfg, n_envs=cfg.n_envs, seed=cfg.seed)
        eval_venv = make_shared_vec_env(cfg, n_envs=1, seed=cfg.eval_seed) if cfg.eval_freq > 0 else None
    else:
        factory = env_factory or default_env_factory(cfg)
        if cfg.batched:
            if not isinstance(getattr(factory, "kwargs", None), dict):
                raise ConfigError("config key 'batched' needs an env factory with the env's keywords (.kwargs),"
                                  f" got {type(factory).__name__}")
            from .batched import make_batched_vec_env

            venv = make_batched_vec_env(factory.kwargs, cfg.batched, cfg.seed, cfg.env_id, procs=cfg.batched_procs)
        else:
            venv = make_vec_env(factory, cfg.n_envs, cfg.seed, subproc=cfg.vec_env == "subproc")
        eval_venv = make_vec_env(factory, 1, cfg.eval_seed, subproc=False) if cfg.eval_freq > 0 else None
        if cfg.batched and eval_venv is not None:  # as deep as the training env's chain (its VecMonitor):
            eval_venv = _pass_through(eval_venv)  # SB3 walks both, level by level, to sync the statistics
    norm = cfg.normalize_obs or cfg.normalize_reward
    if norm:
        venv = VecNormalize(venv, norm_obs=cfg.normalize_obs, norm_reward=cfg.normalize_reward,
                            clip_obs=cfg.clip_obs, gamma=cfg.ppo.gamma if cfg.algo == "ppo" else cfg.sac.gamma)
        if eval_venv is not None:
            eval_venv = VecNormalize(eval_venv, norm_obs=cfg.normalize_obs, norm_reward=False,
                                     clip_obs=cfg.clip_obs, training=False)

    try:
        return _train_on(cfg, run, venv, eval_venv, norm, env_factory, progress, use_tb, entered)
    except BaseException:  # a failure before the run ends: no worker process is left behind
        for env in (venv, eval_venv):
            if env is not None:
                close_vec_env(env, force=True)
        raise


def _train_on(cfg: TrainConfig, run: Path, venv: Any, eval_venv: Any, norm: bool, env_factory: EnvFactory | None,
              progress: bool, use_tb: bool, entered: float) -> TrainResult:
    """The run itself on its built envs (:func:`train`); closes them at the end."""
    scales = residual_scales(cfg) if env_factory is None else None  # the settings its policies act in
    if scales:  # written from the start, for its checkpoints
        from ..evaluation.policy import write_settings

        write_settings(run / "policy.residual.json", scales, cfg.normalize_obs)
    model = _build_model(cfg, venv)
    model.set_logger(_split_logger(run, use_tb))
    n_envs = venv.num_envs
    callbacks, limit = _callbacks(cfg, run, eval_venv, n_envs, progress)
    target = None
    if cfg.target_freq > 0 and not cfg.multi_agent:
        from .target import TargetCallback

        target = TargetCallback(env_factory or default_env_factory(cfg), cfg.target_seeds, cfg.target_freq,
                                run / "target.csv", goal=cfg.target_goal,
                                scenario=cfg.target_scenario)
        callbacks.append(target)

    interrupted = False
    t0 = time.perf_counter()
    try:
        with interruptible():
            model.learn(total_timesteps=cfg.total_timesteps, callback=callbacks, progress_bar=False)
    except KeyboardInterrupt:
        interrupted = True
    wall = time.perf_counter() - t0
    final_ratio = None
    if target is not None and target.env is not None:
        if not interrupted:  # the saved policy itself: the last check flew the weights before the last update
            target.evaluate_now(final=True)
        final_ratio = target.history[-1]["rms_ratio"] if target.history else None
        target.close()
    policy_path = save_policy(model, venv if norm else None, run / "policy.zip", scales)
    result = TrainResult(
        run_dir=run, policy_path=policy_path, timesteps=int(model.num_timesteps), wall_time_s=wall,
        steps_per_s=model.num_timesteps / wall if wall > 0 else 0.0, interrupted=interrupted,
        stopped_by_time_limit=limit.stopped_early,
        last_eval_mean_reward=_last_eval(callbacks), last_train_mean_return=_last_return(model),
        final_rms_ratio=final_ratio,
        time_to_target_s=target.time_to_goal_s if target is not None else None,
        steps_to_target=target.steps_to_goal if target is not None else None,
        setup_s=(target.started if target is not None and target.started else t0) - entered,
    )
    (run / "train_result.json").write_text(json.dumps(
        {k: (str(v) if isinstance(v, Path) else v) for k, v in result.__dict__.items()}, indent=2) + "\n")
    _plot_curve(run)
    for env in (venv, eval_venv):
        if env is not None:
            close_vec_env(env, force=interrupted)
    return result


def _plot_curve(run: Path) -> None:
    """``training_curve.png`` in the run folder: returns and the held-out RMS ratio against steps."""
    from .curve import plot_training_curve

    try:
        plot_training_curve(run, run / "training_curve.png")
    except (FileNotFoundError, ValueError):  # a run too short to have logged a row
        pass


def close_vec_env(venv: Any, force: bool) -> None:
    """Close a (wrapped) VecEnv; after an interrupt, terminate subprocess workers instead.

    An interrupt can land between the sends of ``step_async``, leaving a worker's reply unread;
    SB3's ``close`` would then wait on that pipe for ever, so the workers are simply ended.
    """
    from stable_baselines3.common.vec_env import SubprocVecEnv

    from .batched import BatchedSubprocVecEnv

    inner = venv
    while not isinstance(inner, (SubprocVecEnv, BatchedSubprocVecEnv)) and hasattr(inner, "venv"):
        inner = inner.venv
    if force and isinstance(inner, BatchedSubprocVecEnv):
        inner.terminate()
        return
    if force and isinstance(inner, SubprocVecEnv):
        for proc in inner.processes:
            proc.terminate()
        for proc in inner.processes:
            proc.join(timeout=5)
        inner.closed = True
        return
    try:
        venv.close()
    except (EOFError, BrokenPipeError, ConnectionResetError):
        pass


def _split_logger(run: Path, use_tb: bool) -> Any:
    """progress.csv in the run folder, TensorBoard events under tb/."""
    from stable_baselines3.common.logger import CSVOutputFormat, Logger, TensorBoardOutputFormat

    outputs: list[Any] = [CSVOutputFormat(str(run / "progress.csv"))]
    if use_tb:
        outputs.append(TensorBoardOutputFormat(str(run / "tb")))
    return Logger(folder=str(run), output_formats=outputs)


def _last_eval(callbacks: list[Any]) -> float | None:
    from stable_baselines3.common.callbacks import EvalCallback

    for cb in callbacks:
        if isinstance(cb, EvalCallback) and cb.evaluations_results:
            return float(sum(cb.evaluations_results[-1]) / len(cb.evaluations_results[-1]))
    return None


def _last_return(model: Any) -> float | None:
    buf = getattr(model, "ep_info_buffer", None)
    if not buf:
        return None
    return float(sum(e["r"] for e in buf) / len(buf))
