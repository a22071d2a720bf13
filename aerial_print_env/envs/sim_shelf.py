"""The shelf of chunk simulators not flying an episode: what a reset takes from and gives back to.

A single env keeps every simulator it built (``per_key=None``), so a chunk it has flown resets in
milliseconds. The batched vector env's sub-envs share one shelf: a lane takes an idle simulator of
its next chunk (or builds one) and shelves the one it flew, so the env holds per chunk only as many
as lanes ever flew it at once, instead of one per lane and chunk (each some tens of MB); ``per_key``
caps the idle ones per chunk (the extras are closed, and rebuilt when needed). A simulator is reset
before every episode, so which one a lane gets changes nothing it flies.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Any


class SimShelf:
    """Idle simulator entries ``(sim, paths, tracker)`` by key (chunk, scenario); the extras are closed."""

    def __init__(self, per_key: int | None = None) -> None:
        if per_key is not None and per_key < 0:
            raise ValueError(f"per_key must be None (keep all) or >= 0, got {per_key!r}")
        self.per_key = per_key
        self._idle: dict[Hashable, list[tuple[Any, ...]]] = {}

    def take(self, key: Hashable) -> tuple[Any, ...] | None:
        """An idle entry of ``key`` (now the caller's), or None: build one."""
        idle = self._idle.get(key)
        return idle.pop() if idle else None

    def put(self, key: Hashable, entry: tuple[Any, ...]) -> None:
        """Shelve the caller's entry of ``key``; past ``per_key`` idle ones its simulator is closed."""
        idle = self._idle.setdefault(key, [])
        if self.per_key is None or len(idle) < self.per_key:
            idle.append(entry)
        else:
            entry[0].close()

    def evict(self, drop: Callable[[Hashable], bool]) -> None:
        """Close and forget the idle entries whose key ``drop`` names (a structure the pool evicted)."""
        for key in [k for k in self._idle if drop(k)]:
            for entry in self._idle.pop(key):
                entry[0].close()

    def __len__(self) -> int:
        return sum(len(v) for v in self._idle.values())

    def close(self) -> None:
        """Close every idle simulator."""
        self.evict(lambda key: True)
