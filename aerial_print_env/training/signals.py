"""Ctrl-C handling for training: the main process saves the latest policy, workers stay quiet.

A terminal's Ctrl-C reaches every process of the group; SubprocVecEnv workers that die of it
would break the pipes before the main process can save, so each worker ignores SIGINT and the
main process alone turns it into ``KeyboardInterrupt``.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Any, Callable, Iterator


def ignore_sigint() -> None:
    """Make this process ignore Ctrl-C (called inside vector-env worker processes)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class QuietWorker:
    """A picklable env factory that ignores SIGINT in the process where it builds the env."""

    def __init__(self, factory: Callable[[], Any], in_subprocess: bool) -> None:
        self.factory = factory
        self.in_subprocess = in_subprocess

    def __call__(self) -> Any:
        if self.in_subprocess:
            ignore_sigint()
        return self.factory()


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


@contextlib.contextmanager
def interruptible() -> Iterator[None]:
    """Turn SIGINT and SIGTERM into KeyboardInterrupt while inside, whatever was inherited.

    A process started in the background by a non-interactive shell inherits SIGINT ignored, and
    ``kill`` sends SIGTERM: both should still stop training with the latest policy saved.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGINT, _raise_interrupt)
    signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
