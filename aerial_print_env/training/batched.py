"""An SB3 ``VecEnv`` over the batched vector env: N sub-envs of one MuJoCo world as N VecEnv slots.

The batched env (:class:`~aerial_print_env.envs.vector.AerialPrintVectorEnv`) autoresets in the
same step, as SB3 expects: an ended slot's last observation goes to
``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` says whether the time
cap ended it. Episode returns for SB3's logger come from ``VecMonitor`` (:func:`make_batched_vec_env`).

One batched env runs on one core; :class:`BatchedSubprocVecEnv` runs P of them, N lanes each, in P
worker processes (SB3's ``SubprocVecEnv`` pattern, one pipe per worker) and joins them into one
VecEnv of P * N slots: slot ``p * N + i`` is lane ``i`` of worker ``p``, seeded ``seed + p * N + i``
as ``VecEnv.seed`` numbers P * N slots.

One world flies one scenario, so a batched env refuses ``env.scenarios``; training over a mix of
worlds gives each worker its own (:func:`worker_kwargs`): with scenarios ``s_0 .. s_{k-1}`` and P a
multiple of k, worker ``p`` flies ``s_{p mod k}`` laid over the config, as the single env lays the
scenario it draws, so every scenario gets P / k workers of N lanes (the mix is fixed per slot, not
drawn per episode).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv


class BatchedVecEnv(VecEnv):
    """SB3 view of one Gymnasium ``VectorEnv`` with ``AutoresetMode.SAME_STEP``."""

    def __init__(self, venv: Any) -> None:
        from gymnasium.vector import AutoresetMode

        mode = venv.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ValueError(f"BatchedVecEnv needs a vector env that autoresets in the same step, got {mode!r}")
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seeds = list(self._seeds) if any(s is not None for s in self._seeds) else None  # one per lane
        obs, _ = self.venv.reset(seed=seeds)
        self._reset_seeds()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        obs, reward, terminated, truncated, info = self.venv.step(self._actions)
        done = terminated | truncated
        infos = [_unbatch(info, i) for i in range(self.num_envs)]
        for i in np.flatnonzero(done):
            final = _unbatch(info["final_info"], i) if "final_info" in info else {}
            final["terminal_observation"] = info["final_obs"][i]
            final["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            infos[i] = final
        return obs, reward.astype(np.float32), done, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        if attr_name == "render_mode":  # the batched env's, for every slot: it renders its render_env
            return [self.venv.render_mode for _ in self._get_indices(indices)]
        return [getattr(self.venv.envs[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        for i in self._get_indices(indices):
            setattr(self.venv.envs[i], attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> list[Any]:
        return [getattr(self.venv.envs[i], method_name)(*args, **kwargs) for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def render(self, mode: str | None = None) -> np.ndarray | None:
        return self.venv.render()


def _unbatch(info: dict, i: int) -> dict:
    """Sub-env ``i``'s entries of a batched Gymnasium info dict (keys it has, per the ``_key`` masks)."""
    out = {}
    for key, value in info.items():
        if key.startswith("_") or key in ("final_obs", "final_info"):
            continue
        mask = info.get("_" + key)
        if mask is not None and not mask[i]:
            continue
        out[key] = _unbatch(value, i) if isinstance(value, dict) else value[i]
    return out


def worker_kwargs(kwargs: dict[str, Any], procs: int) -> list[dict[str, Any]]:
    """The env keywords of each of ``procs`` batched workers: ``kwargs`` itself, or with
    ``overrides.env.scenarios`` set, worker p's scenario (the p mod k-th) laid over the rest."""
    from ..config import ConfigError
    from ..config.schema import merge
    from ..envs.common import scenario_overrides

    overrides = kwargs.get("overrides") or {}
    names = list((overrides.get("env") or {}).get("scenarios") or ())
    if not names:
        return [dict(kwargs) for _ in range(procs)]
    if procs % len(names):
        raise ConfigError(f"config key 'batched_procs' ({procs}) must be a multiple of the {len(names)} scenarios"
                          f" of env.scenarios ({names}): each batched worker flies one of them")
    env = {k: v for k, v in overrides["env"].items() if k != "scenarios"}
    base = {**overrides, "env": env}
    out = []
    for p in range(procs):
        kw = dict(kwargs)
        kw["overrides"] = merge(base, scenario_overrides(names[p % len(names)]))
        out.append(kw)
    return out


def _batched(kwargs: dict[str, Any], num_envs: int, env_id: str) -> BatchedVecEnv:
    """One batched env of ``num_envs`` sub-envs, as an (unseeded) SB3 VecEnv."""
    import gymnasium as gym

    import aerial_print_env.envs  # noqa: F401  (registers AerialPrint-v0)

    return BatchedVecEnv(gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs))


def _worker(remote: Any, parent: Any, kwargs: dict[str, Any], num_envs: int, env_id: str) -> None:
    """A worker process: one batched env, driven by ``(command, data)`` messages on ``remote``; it
    ignores Ctrl-C, which the main process alone turns into a stop (``training/signals.py``)."""
    from .signals import ignore_sigint

    ignore_sigint()
    parent.close()
    env = None
    try:
        env = _batched(kwargs, num_envs, env_id)
        remote.send(("ok", None))
        while True:
            cmd, data = remote.recv()
            if cmd == "step":
                remote.send(("ok", env.step(data)))
            elif cmd == "reset":
                env._seeds = list(data) if data is not None else [None] * env.num_envs  # the lanes' seeds
                remote.send(("ok", env.reset()))
            elif cmd == "get_attr":
                remote.send(("ok", env.get_attr(data[0], data[1])))
            elif cmd == "set_attr":
                remote.send(("ok", env.set_attr(data[0], data[1], data[2])))
            elif cmd == "env_method":
                name, args, kw, idx = data
                remote.send(("ok", env.env_method(name, *args, indices=idx, **kw)))
            elif cmd == "render":
                remote.send(("ok", env.render()))
            elif cmd == "close":
                break
            else:
                raise ValueError(f"unknown worker command {cmd!r}")
    except KeyboardInterrupt:
        pass
    except Exception as exc:  # the parent raises it, with the worker's message
        import traceback

        remote.send(("error", f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"))
    finally:
        if env is not None:
            env.close()
        remote.close()


class BatchedSubprocVecEnv(VecEnv):
    """``procs`` batched envs of ``num_envs`` lanes each, one per worker process, as one SB3 VecEnv
    of ``procs * num_envs`` slots (slot ``p * num_envs + i``: worker ``p``'s lane ``i``)."""

    def __init__(self, kwargs: dict[str, Any], num_envs: int, procs: int, env_id: str = "AerialPrint-v0",
                 start_method: str | None = None) -> None:
        import multiprocessing as mp

        if not isinstance(procs, (int, np.integer)) or procs < 1:
            raise ValueError(f"procs must be a positive integer, got {procs!r}")
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs (lanes per process) must be a positive integer, got {num_envs!r}")
        self.lanes, self.procs = int(num_envs), int(procs)
        if start_method is None:  # as SB3's SubprocVecEnv: forkserver where there is one (fork-safe)
            start_method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
        ctx = mp.get_context(start_method)
        self.remotes, self.processes = [], []
        self._owed: set[int] = set()  # the workers whose reply to the last command is not read yet
        for kw in worker_kwargs(kwargs, self.procs):
            remote, work = ctx.Pipe()
            proc = ctx.Process(target=_worker, args=(work, remote, kw, self.lanes, env_id), daemon=True)
            proc.start()
            work.close()
            self.remotes.append(remote)
            self.processes.append(proc)
        self._owed = set(range(len(self.remotes)))  # each worker reports once its env is built
        self.closed = False
        try:
            self._gather()  # every worker built its env
            self._send(0, ("get_attr", ("observation_space", [0])))
            obs_space = self._receive(0)[0]
            self._send(0, ("get_attr", ("action_space", [0])))
            act_space = self._receive(0)[0]
        except BaseException:
            self.close()
            raise
        super().__init__(self.procs * self.lanes, obs_space, act_space)
        self.waiting = False

    def _send(self, p: int, message: tuple) -> None:
        self.remotes[p].send(message)
        self._owed.add(p)

    def _receive(self, p: int) -> Any:
        status, value = self.remotes[p].recv()
        self._owed.discard(p)
        if status == "error":
            raise RuntimeError(f"a batched env worker failed: {value}")
        return value

    def _gather(self) -> list[Any]:
        """Every worker's reply, in order; on a worker's error the others' replies stay owed (``close``)."""
        return [self._receive(p) for p in range(len(self.remotes))]

    def _split(self, indices: Any) -> dict[int, list[int]]:
        """Slot indices grouped by worker: worker -> its lane indices."""
        out: dict[int, list[int]] = {}
        for k in self._get_indices(indices):
            out.setdefault(k // self.lanes, []).append(k % self.lanes)
        return out

    def reset(self) -> np.ndarray:
        n = self.lanes
        for p, remote in enumerate(self.remotes):
            seeds = self._seeds[p * n:(p + 1) * n]
            self._send(p, ("reset", None if all(s is None for s in seeds) else seeds))
        obs = np.concatenate(self._gather())
        self._reset_seeds()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions)
        if len(actions) != self.num_envs:
            raise ValueError(f"actions must have one row per slot ({self.num_envs}), got {len(actions)}")
        n = self.lanes
        for p in range(len(self.remotes)):
            self._send(p, ("step", actions[p * n:(p + 1) * n]))
        self.waiting = True

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        results = self._gather()
        self.waiting = False
        obs, rewards, dones, infos = zip(*results)
        return np.concatenate(obs), np.concatenate(rewards), np.concatenate(dones), [i for part in infos for i in part]

    def close(self) -> None:
        """Read the replies still owed (a step cut short by a worker's error or an interrupt), waiting
        at most 30 s for each, then stop every worker (ended if it does not stop)."""
        if getattr(self, "closed", True):
            return
        for p in sorted(self._owed):
            try:
                if self.remotes[p].poll(30):
                    self.remotes[p].recv()
            except (BrokenPipeError, EOFError, OSError):
                pass
        self._owed.clear()
        self.waiting = False
        for remote in self.remotes:
            try:
                remote.send(("close", None))
            except (BrokenPipeError, EOFError, OSError):
                pass
        for proc in self.processes:
            proc.join(timeout=30)
            if proc.is_alive():
                proc.terminate()
        self.closed = True

    def terminate(self) -> None:
        """End the workers at once, owed replies unread (after an interrupt)."""
        for proc in self.processes:
            proc.terminate()
        for proc in self.processes:
            proc.join(timeout=5)
        self._owed.clear()
        self.closed = True

    def _per_worker(self, cmd: str, make: Any, indices: Any) -> list[Any]:
        """One command per worker for its lanes among ``indices``; the results in the order of ``indices``."""
        slots = list(self._get_indices(indices))
        groups = self._split(slots)
        for p, lanes in groups.items():
            self._send(p, (cmd, make(lanes)))
        by_slot: dict[int, list[Any]] = {}
        for p, lanes in groups.items():
            for lane, value in zip(lanes, self._receive(p)):
                by_slot.setdefault(p * self.lanes + lane, []).append(value)
        return [by_slot[k].pop(0) for k in slots]

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return self._per_worker("get_attr", lambda lanes: (attr_name, lanes), indices)

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        groups = self._split(indices)
        for p, lanes in groups.items():
            self._send(p, ("set_attr", (attr_name, value, lanes)))
        for p in groups:
            self._receive(p)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> list[Any]:
        return self._per_worker("env_method", lambda lanes: (method_name, args, kwargs, lanes), indices)

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def render(self, mode: str | None = None) -> np.ndarray | None:
        """Worker 0's batched env's frame (its ``render_env``)."""
        self._send(0, ("render", None))
        return self._receive(0)


def make_batched_vec_env(kwargs: dict[str, Any], num_envs: int, seed: int, env_id: str = "AerialPrint-v0",
                         procs: int = 1) -> Any:
    """A monitored SB3 VecEnv of ``procs`` batched envs of ``num_envs`` sub-envs each (seeds ``seed + k``
    for slot k): one in this process when ``procs`` is 1, else one per worker process."""
    from stable_baselines3.common.vec_env import VecMonitor

    if procs == 1:
        out = VecMonitor(_batched(worker_kwargs(kwargs, 1)[0], num_envs, env_id))
    else:
        out = VecMonitor(BatchedSubprocVecEnv(kwargs, num_envs, procs, env_id))
    out.seed(seed)
    return out
