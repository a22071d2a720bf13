"""One shared residual policy for every UAV of the fleet, trained with RLlib's PPO (``baselines/train_rllib.py``).

The stable-baselines3 path (``train_residual.py --multi-agent``) runs every copy of the fleet in one
process. RLlib spreads the sampling over env runners, Ray actors on one machine or on a whole
cluster, while one learner updates the policy. Every agent ``uav_i`` maps to one RLModule,
``shared`` (parameter sharing); the environment is :class:`~aerial_print_env.training.rllib_env.FleetMultiAgentEnv`
(the ParallelEnv in residual mode, agents leaving as they finish or fail).

Ray is an optional dependency (``pip install -e ".[rllib]"``): this module imports it only inside
the functions that need it, so the package and ``--help`` work without it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

MODULE_ID = "shared"
#: the residual scales of baselines/configs/ppo.yaml (8 mm, 0.1 m/s^2 at |a| = 1): with the env's defaults
#: (2 cm, 2 m/s^2) exploration noise alone drives a nozzle printing a first layer into the ground
FINE_RESIDUAL = {"residual_position": 0.008, "residual_acceleration": 0.1}
RAY_MISSING = 'RLlib training needs ray[rllib]: pip install -e ".[rllib]"'


@dataclass(frozen=True)
class RLlibSettings:
    """A run of :func:`train_rllib`: the cluster, the sampling, PPO's settings, the network, the env.

    ``train_batch_size`` counts env steps (one step of the whole fleet) per iteration;
    ``env_config`` is the plain-data config of :func:`~aerial_print_env.training.rllib_env.fleet_env_kwargs`.
    """

    iterations: int = 20
    seed: int = 0
    address: str | None = None  # None: RAY_ADDRESS if set, else a local Ray started for this run
    num_env_runners: int = 2
    num_envs_per_env_runner: int = 1
    rollout_fragment_length: int | str = "auto"
    train_batch_size: int = 4000
    minibatch_size: int = 256
    num_epochs: int = 10
    lr: float = 3e-4
    gamma: float = 0.99
    lambda_: float = 0.95
    clip_param: float = 0.2
    entropy_coeff: float = 0.0
    hidden: tuple[int, ...] = (64, 64)  # the policy's and, separately, the value function's hidden layers
    activation: str = "tanh"
    log_std_init: float | None = -1.0  # initial log std of the Gaussian residual, as SB3's (None: RLlib's, 0)
    normalize_obs: bool = True  # running mean/std of the observations (RLlib's MeanStdFilter), as VecNormalize
    env_config: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("iterations", "num_envs_per_env_runner", "train_batch_size", "minibatch_size", "num_epochs"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.num_env_runners < 0:
            raise ValueError(f"num_env_runners must be >= 0, got {self.num_env_runners}")
        if not self.hidden or min(self.hidden) < 1:
            raise ValueError(f"hidden must be one or more positive layer sizes, got {self.hidden}")


@dataclass
class RLlibResult:
    """What a run produced: the checkpoint, the metrics file, one record per iteration, the weights."""

    checkpoint: Path
    metrics_path: Path
    iterations: list[dict[str, Any]]
    initial_weights: dict[str, Any]
    final_weights: dict[str, Any]
    wall_time_s: float


def _shared_policy(agent_id: Any, episode: Any = None, **kwargs: Any) -> str:
    """Every UAV acts with the one shared module (parameter sharing)."""
    return MODULE_ID


def on_episode_end(episode: Any, metrics_logger: Any = None, **kwargs: Any) -> None:
    """Log what each finished fleet episode did: its return, UAVs failed and finished, the print's RMS and coverage.

    RLlib passes only the episode's last piece when sampling cut it, so the figures come from the
    env's own summary of the whole episode (:data:`~aerial_print_env.training.rllib_env.EPISODE_KEY`
    in the last step's infos: its return, UAVs failed and finished); the last step's infos also hold
    the whole print's ``metrics``. Logged as sums, which RLlib resets every iteration, so
    :func:`iteration_record` can give means over this iteration's episodes alone, whatever RLlib's
    smoothing window (``metrics_num_episodes_for_smoothing``) does to its own ``episode_return_mean``.
    """
    if metrics_logger is None:
        return
    from .rllib_env import EPISODE_KEY

    failed = finished = 0
    print_metrics = summary = None
    for sa in episode.agent_episodes.values():
        info = sa.get_infos(-1) or {}
        failed += bool(info.get("failure"))
        finished += bool(info.get("finished"))
        print_metrics = info.get("metrics", print_metrics)
        summary = info.get(EPISODE_KEY, summary)
    if summary is not None:  # the whole episode's, which the env kept (RLlib hands over only its last piece)
        values = {"fleet_episodes": 1, "fleet_return": float(summary["return"]), "uav_failures": summary["failed"],
                  "uav_finished": summary["finished"]}
    else:
        values = {"fleet_episodes": 1, "fleet_return": float(episode.get_return()), "uav_failures": failed,
                  "uav_finished": finished}
    if isinstance(print_metrics, dict):
        rms, coverage = _number(print_metrics.get("rms_mm")), _number(print_metrics.get("coverage"))
        if rms is not None and coverage is not None:
            values.update(print_episodes=1, print_rms_mm=rms, print_coverage=coverage)
    for key, v in values.items():
        metrics_logger.log_value(key, v, reduce="sum")


def _mean_std_filter(env: Any = None, spaces: Any = None, device: Any = None) -> Any:
    from ray.rllib.connectors.env_to_module import MeanStdFilter

    return MeanStdFilter(multi_agent=True)


def build_config(s: RLlibSettings) -> Any:
    """The PPOConfig (RLlib's new API stack) of a run: one ``shared`` module for all agents."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    from .rllib_env import FleetMultiAgentEnv

    runners: dict[str, Any] = {"num_env_runners": s.num_env_runners,
                               "num_envs_per_env_runner": s.num_envs_per_env_runner,
                               "rollout_fragment_length": s.rollout_fragment_length}
    if s.normalize_obs:
        runners["env_to_module_connector"] = _mean_std_filter
    return (
        PPOConfig()
        .environment(FleetMultiAgentEnv, env_config={**dict(s.env_config), "seed": s.seed})
        .multi_agent(policies={MODULE_ID}, policy_mapping_fn=_shared_policy)
        .env_runners(**runners)
        .training(train_batch_size_per_learner=s.train_batch_size, minibatch_size=s.minibatch_size,
                  num_epochs=s.num_epochs, lr=s.lr, gamma=s.gamma, lambda_=s.lambda_, clip_param=s.clip_param,
                  entropy_coeff=s.entropy_coeff)
        .callbacks(on_episode_end=on_episode_end)
        .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=list(s.hidden), fcnet_activation=s.activation,
                                                   vf_share_layers=False))
        .debugging(seed=s.seed)
    )


def _ray_init(address: str | None) -> bool:
    """Connect to ``address`` (or ``RAY_ADDRESS``), else start a local Ray; True when we started it.

    A local Ray's workers get the driver's ``aerial_print_env`` first on their path, so a
    checkout run with ``PYTHONPATH`` is the package they import too.
    """
    import ray

    if ray.is_initialized():
        return False
    address = address or os.environ.get("RAY_ADDRESS") or None
    if address:
        ray.init(address=address)
        return False
    import aerial_print_env

    root = str(Path(aerial_print_env.__file__).resolve().parents[1])
    path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH", "")) if p)
    ray.init(include_dashboard=False, runtime_env={"env_vars": {"PYTHONPATH": path}})
    return True


def set_initial_log_std(algo: Any, value: float) -> None:
    """Start the shared policy's Gaussian at log std ``value`` for every observation, then send it to the env runners.

    RLlib's default head outputs mean and log std from the last hidden layer and starts near log
    std 0: std 1 on [-1, 1] actions, the full residual as noise, which crashes UAVs. Zeroing the log
    std half of the head's last layer and setting its bias starts a state-independent std (as
    SB3's ``log_std_init``) that PPO may then make state-dependent.
    """
    import numpy as np

    weights = algo.learner_group.get_weights(module_ids=[MODULE_ID])
    state = {k: np.array(v, copy=True) for k, v in weights[MODULE_ID].items()}
    layers = sorted((k for k in state if k.startswith("pi.net.mlp.") and k.endswith(".bias")),
                    key=lambda k: int(k.split(".")[3]))
    if not layers:
        raise RuntimeError(f"no policy head in the shared module's weights: {sorted(state)}")
    bias = layers[-1]
    half = state[bias].shape[0] // 2
    state[bias][half:] = value
    state[bias.removesuffix("bias") + "weight"][half:] = 0.0
    algo.learner_group.set_weights({MODULE_ID: state})
    # straight into every env runner's module: sync_weights would send the learner's weights seq no,
    # which remote runners already hold, and they would keep their old weights
    algo.env_runner_group.foreach_env_runner(_ModuleLoader(state), local_env_runner=True)


class _ModuleLoader:
    """Load a state dict into an env runner's shared module (picklable, for remote runners)."""

    def __init__(self, state: dict[str, Any]) -> None:
        self.state = state

    def __call__(self, env_runner: Any) -> None:
        env_runner.module[MODULE_ID].set_state(self.state)


def _weights(algo: Any) -> dict[str, Any]:
    """The learner's weights of the shared module, as numpy arrays."""
    import numpy as np

    state = algo.learner_group.get_weights(module_ids=[MODULE_ID])[MODULE_ID]
    return {k: np.array(v, copy=True) for k, v in state.items()}


def _number(x: Any) -> float | None:
    """A finite float, or None (RLlib reports NaN or nothing before the first finished episode)."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _ratio(total: Any, count: Any) -> float | None:
    """total / count, or None without a count."""
    t, c = _number(total), _number(count)
    return None if t is None or not c else t / c


def iteration_record(result: dict[str, Any]) -> dict[str, Any]:
    """The figures of one ``algo.train()`` result that the metrics JSON keeps."""
    runners = result.get("env_runners", {})
    learner = result.get("learners", {}).get(MODULE_ID, {})
    agent_returns = runners.get("agent_episode_returns_mean") or {}
    agent_steps = runners.get("agent_steps") or {}
    lifetime_agent_steps = runners.get("num_agent_steps_sampled_lifetime", 0)
    if isinstance(lifetime_agent_steps, dict):
        lifetime_agent_steps = sum(lifetime_agent_steps.values())
    n = _number(runners.get("fleet_episodes"))
    return {
        "iteration": int(result.get("training_iteration", 0)),
        "episode_return_mean": _number(runners.get("episode_return_mean")),  # RLlib's, smoothed by its window
        "episode_len_mean": _number(runners.get("episode_len_mean")),
        "agent_episode_return_mean": {k: _number(v) for k, v in sorted(agent_returns.items())},
        "agent_episode_len_mean": {k: _number(v) for k, v in sorted(agent_steps.items())},
        # means over the episodes that ended in this iteration (on_episode_end's sums)
        "iter_episodes": int(n or 0),
        "iter_episode_return_mean": _ratio(runners.get("fleet_return"), n),
        "iter_uav_failures_mean": _ratio(runners.get("uav_failures"), n),
        "iter_uav_finished_mean": _ratio(runners.get("uav_finished"), n),
        "iter_print_rms_mm_mean": _ratio(runners.get("print_rms_mm"), runners.get("print_episodes")),
        "iter_print_coverage_mean": _ratio(runners.get("print_coverage"), runners.get("print_episodes")),
        "num_episodes": int(runners.get("num_episodes", 0) or 0),
        "num_episodes_lifetime": int(runners.get("num_episodes_lifetime", 0) or 0),
        "env_steps_sampled": int(runners.get("num_env_steps_sampled", 0) or 0),
        "env_steps_sampled_lifetime": int(result.get("num_env_steps_sampled_lifetime")
                                          or runners.get("num_env_steps_sampled_lifetime", 0) or 0),
        "agent_steps_sampled_lifetime": int(lifetime_agent_steps or 0),
        "policy_loss": _number(learner.get("policy_loss")),
        "vf_loss": _number(learner.get("vf_loss")),
        "entropy": _number(learner.get("entropy")),
        "time_this_iter_s": _number(result.get("time_this_iter_s")),
        "time_total_s": _number(result.get("time_total_s")),
    }


def train_rllib(s: RLlibSettings, out: str | Path, log: Any = None) -> RLlibResult:
    """Train the shared policy for ``s.iterations`` PPO iterations; save a checkpoint and ``metrics.json``.

    ``out/checkpoint`` is RLlib's Algorithm checkpoint (``Algorithm.from_checkpoint`` resumes it;
    the policy alone is ``out/checkpoint/learner_group/learner/rl_module/shared``);
    ``out/metrics.json`` holds the settings and one record per iteration (episode return mean,
    env steps, times, losses), the setup times and how far the weights moved. Raises ImportError
    naming the extra when ray is missing.
    """
    try:
        import ray
    except ImportError as exc:  # pragma: no cover - exercised only without ray
        raise ImportError(RAY_MISSING) from exc
    import numpy as np

    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    started = _ray_init(s.address)
    t_ray = time.perf_counter()
    algo = None
    try:
        algo = build_config(s).build_algo()
        t_build = time.perf_counter()
        if s.log_std_init is not None:
            set_initial_log_std(algo, s.log_std_init)
        initial = _weights(algo)
        records: list[dict[str, Any]] = []
        metrics_path = out / "metrics.json"

        def write_metrics(checkpoint: Path | None, interrupted: bool, final: dict | None = None) -> dict[str, Any]:
            """metrics.json as it stands (atomically): after every iteration, so an interrupt keeps them
            (``final``: the learner's weights now, when the caller already holds them)."""
            final = _weights(algo) if final is None else final
            metrics = {
                "ray_version": ray.__version__,
                "settings": _jsonable(dataclasses.asdict(s)),
                "cluster_resources": {k: float(v) for k, v in ray.cluster_resources().items() if "node:" not in k},
                "iterations": records,
                "weights_change_l2": math.sqrt(sum(float(np.sum((final[k] - initial[k]) ** 2)) for k in final)),
                "checkpoint": None if checkpoint is None else str(
                    checkpoint.relative_to(out.resolve()) if checkpoint.is_relative_to(out.resolve()) else checkpoint),
                "ray_init_s": t_ray - t0,  # start (or join) Ray
                "build_s": t_build - t_ray,  # the algorithm: env runner actors, their envs, the learner
                "wall_time_s": time.perf_counter() - t0,
                "interrupted": interrupted,
            }
            tmp = metrics_path.with_name(metrics_path.name + ".tmp")
            tmp.write_text(json.dumps(metrics, indent=2) + "\n")
            tmp.replace(metrics_path)
            return metrics

        interrupted = False
        try:
            for _ in range(s.iterations):
                rec = iteration_record(algo.train())
                records.append(rec)
                write_metrics(None, False)
                ret = rec["iter_episode_return_mean"]
                log(f"iteration {rec['iteration']}: episode return mean "
                    f"{'-' if ret is None else f'{ret:.4g}'}, {rec['env_steps_sampled_lifetime']} env steps, "
                    f"{rec['time_this_iter_s'] or 0:.1f} s")
        except KeyboardInterrupt:  # keep what was trained: the checkpoint and the metrics of the iterations done
            interrupted = True
            log(f"interrupted after {len(records)} iterations: saving the checkpoint")
        final = _weights(algo)
        checkpoint = Path(algo.save_to_path((out / "checkpoint").resolve()))
        metrics = write_metrics(checkpoint, interrupted, final)
        if interrupted:
            raise KeyboardInterrupt(f"training stopped after {len(records)} iterations; {out} keeps them")
        return RLlibResult(checkpoint, metrics_path, records, initial, final, metrics["wall_time_s"])
    finally:
        if algo is not None:
            algo.stop()
        if started:
            ray.shutdown()


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    return x


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``baselines/train_rllib.py``."""
    p = argparse.ArgumentParser(
        prog="train_rllib.py",
        description="Train one shared residual policy for every UAV of the fleet with RLlib's PPO"
                    " (local Ray by default, a cluster with --address or RAY_ADDRESS).")
    p.add_argument("--address", default=None,
                   help="Ray cluster to join ('auto', 'HOST:6379', 'ray://HOST:10001'; default: RAY_ADDRESS, "
                        "else a local Ray)")
    p.add_argument("--num-env-runners", type=int, default=2,
                   help="sampling actors (default 2; 0: sample in the driver)")
    p.add_argument("--envs-per-runner", type=int, default=1, help="fleet copies per env runner (default 1)")
    p.add_argument("--iterations", type=int, default=20, help="PPO iterations (default 20)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=None, help="run folder (default runs/rllib-<seed>-<time>)")
    p.add_argument("--scenario", default="disturbed",
                   help="scenario of configs/ or a YAML path (default disturbed; 'none': the config's own)")
    p.add_argument("--small-world", action="store_true", help="the two-UAV slab (envs.small_world): a smoke run")
    p.add_argument("--policy-rate-hz", type=float, default=10.0, help="policy rate (env.policy_rate_hz; default 10)")
    p.add_argument("--max-episode-s", type=float, default=None, help="truncate episodes here (env.max_episode_s)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="any env config key, e.g. --set env.residual_position=0.02 --set fleet.count=4 (repeatable;"
                        " env.residual_position 0.008 and env.residual_acceleration 0.1 by default, as ppo.yaml)")
    p.add_argument("--hidden", type=int, nargs="+", default=[64, 64], help="policy/value hidden layers (default 64 64)")
    p.add_argument("--activation", choices=("tanh", "relu"), default="tanh")
    p.add_argument("--log-std-init", type=float, default=-1.0,
                   help="initial log std of the Gaussian residual (default -1, as train_residual.py)")
    p.add_argument("--train-batch-size", type=int, default=4000, help="env steps per iteration (default 4000)")
    p.add_argument("--minibatch-size", type=int, default=256)
    p.add_argument("--num-epochs", type=int, default=10)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--no-normalize-obs", action="store_true", help="no running mean/std filter on observations")
    return p


def settings_from_args(args: argparse.Namespace) -> RLlibSettings:
    """RLlibSettings from parsed arguments (the env config as plain data, for remote env runners)."""
    from ..config.schema import merge, parse_override

    overrides: dict[str, Any] = {"env": {"policy_rate_hz": args.policy_rate_hz, **FINE_RESIDUAL}}
    if args.max_episode_s is not None:
        overrides["env"]["max_episode_s"] = args.max_episode_s
    for text in args.overrides:
        overrides = merge(overrides, parse_override(text))
    scenario = None if args.scenario.lower() == "none" else args.scenario
    if scenario:
        from ..evaluation.scenarios import scenario_path

        path = scenario_path(scenario)  # checked here, not in a remote actor
        # a name of configs/ travels as the name (another machine's package lies elsewhere); a file as its path
        scenario = scenario if Path(scenario).suffix not in (".yaml", ".yml") else str(path.resolve())
    return RLlibSettings(
        iterations=args.iterations, seed=args.seed, address=args.address, num_env_runners=args.num_env_runners,
        num_envs_per_env_runner=args.envs_per_runner, train_batch_size=args.train_batch_size,
        minibatch_size=args.minibatch_size, num_epochs=args.num_epochs, lr=args.lr, hidden=tuple(args.hidden),
        activation=args.activation, log_std_init=args.log_std_init, normalize_obs=not args.no_normalize_obs,
        env_config={"scenario": scenario, "small_world": bool(args.small_world), "overrides": overrides})


def main(argv: Sequence[str] | None = None) -> int:
    """Parse, check, train; 2 on a bad argument or a missing ray."""
    from ..config.schema import ConfigError

    args = build_parser().parse_args(argv)
    try:
        s = settings_from_args(args)
    except (ConfigError, ValueError) as exc:
        print(f"train_rllib: error: {exc}", file=sys.stderr)
        return 2
    try:
        import ray.rllib  # noqa: F401
    except ImportError:
        print(f"train_rllib: error: {RAY_MISSING}", file=sys.stderr)
        return 2
    out = args.out or Path("runs") / f"rllib-seed{s.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    print(f"training PPO (RLlib) on the fleet ({'small world' if args.small_world else 'config mesh'}, "
          f"{s.env_config['scenario'] or 'no scenario'}), {s.iterations} iterations of {s.train_batch_size} env "
          f"steps, {s.num_env_runners} env runners, seed {s.seed} -> {out}", file=sys.stderr)
    try:
        result = train_rllib(s, out)
    except KeyboardInterrupt as exc:
        print(f"train_rllib: {exc or 'interrupted'}", file=sys.stderr)
        return 130
    last = result.iterations[-1] if result.iterations else {}
    print(f"done: {last.get('env_steps_sampled_lifetime', 0)} env steps in {result.wall_time_s:.0f} s; "
          f"checkpoint {result.checkpoint}; metrics {result.metrics_path}", file=sys.stderr)
    return 0
