"""Exact bin packing of chunk material needs into UAV capacities (the paper's Section III-C).

Each UAV may print several chunks while its material lasts, so "can this fleet print these
chunks?" is a bin-packing decision with bins of (possibly) different sizes. The sizes we meet are
small (tens of items, up to 64 bins), so we answer it exactly:

* :func:`first_fit_decreasing` is the fast first try (items largest first, each into the first
  UAV, largest first, with room for it);
* :func:`pack` tries it, then runs an exact depth-first branch and bound (items largest first,
  symmetric bins tried once, failed states memoised, a capacity bound pruning) bounded by a count
  of search nodes (``node_limit``, default :data:`DEFAULT_NODE_LIMIT`), so whether an instance is
  decided never depends on the machine's speed. A wall-clock budget ``time_limit_s`` is an explicit
  opt-in (0, the default, is off): with it, the branch and bound also stops at the deadline and a
  MILP through scipy's HiGHS gets the time that is left.

Both return the UAV index of every item (in the caller's item order), or ``None`` when no
assignment exists. An item fits when its size is at most the remaining capacity plus ``tol``
(relative to the largest capacity), so that volumes computed in floating point do not flip the
answer.
"""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np

__all__ = ["BinPackingTimeout", "DEFAULT_NODE_LIMIT", "first_fit_decreasing", "pack", "lower_bound_bins"]

_REL_TOL = 1e-9
DEFAULT_NODE_LIMIT = 1_000_000  # branch-and-bound nodes of pack() when no limit is given: a count, not seconds


class BinPackingTimeout(ValueError):
    """Neither the exact search nor the MILP decided the instance within the time (or node) limit."""


def _check(sizes: Sequence[float], capacities: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    s = np.asarray(sizes, dtype=float).reshape(-1)
    c = np.asarray(capacities, dtype=float).reshape(-1)
    if s.size and (not np.all(np.isfinite(s)) or np.any(s < 0)):
        raise ValueError(f"bin packing: item sizes must be finite and >= 0, got {s.tolist()}")
    if c.size == 0:
        raise ValueError("bin packing: at least one capacity is needed, got none")
    if not np.all(np.isfinite(c)) or np.any(c < 0):
        raise ValueError(f"bin packing: capacities must be finite and >= 0, got {c.tolist()}")
    return s, c


def first_fit_decreasing(
    sizes: Sequence[float], capacities: Sequence[float], *, tol: float | None = None
) -> tuple[int, ...] | None:
    """Greedy assignment (largest item first into the first, largest, UAV with room), or None if it fails."""
    s, c = _check(sizes, capacities)
    eps = _REL_TOL * float(c.max()) if tol is None else tol
    bins = sorted(range(c.size), key=lambda j: (-c[j], j))
    room = c.copy()
    out = [-1] * s.size
    for i in sorted(range(s.size), key=lambda i: (-s[i], i)):
        for j in bins:
            if s[i] <= room[j] + eps:
                room[j] -= s[i]
                out[i] = j
                break
        else:
            return None
    return tuple(out)


def lower_bound_bins(total: float, capacities: Sequence[float]) -> int:
    """Fewest UAVs whose capacities (largest first) add up to ``total``; 0 if the fleet cannot."""
    c = np.sort(np.asarray(capacities, dtype=float))[::-1]
    reach = np.cumsum(c)
    eps = _REL_TOL * float(c.max())
    k = int(np.searchsorted(reach, total - eps, side="left"))
    return k + 1 if k < c.size else 0


def pack(
    sizes: Sequence[float],
    capacities: Sequence[float],
    *,
    time_limit_s: float = 0.0,
    tol: float | None = None,
    node_limit: int | None = None,
) -> tuple[int, ...] | None:
    """Exact: the UAV index of every item so that no UAV exceeds its capacity, or None if impossible.

    Raises :class:`BinPackingTimeout` if the instance is still undecided after ``node_limit``
    branch-and-bound nodes (default :data:`DEFAULT_NODE_LIMIT`; no MILP: a deterministic answer),
    or, with the opt-in ``time_limit_s`` > 0 and no ``node_limit``, after that many seconds of branch
    and bound and then MILP (the answer then depends on the machine's speed).
    """
    s, c = _check(sizes, capacities)
    eps = _REL_TOL * float(c.max()) if tol is None else tol
    if s.size == 0:
        return ()
    if s.sum() > c.sum() + eps * s.size or s.max() > c.max() + eps:
        return None
    ffd = first_fit_decreasing(s, c, tol=eps)
    if ffd is not None:
        return ffd
    if time_limit_s < 0:
        raise ValueError(f"bin packing: time_limit_s must be >= 0 (0: off), got {time_limit_s!r}")
    if node_limit is None and time_limit_s == 0:
        node_limit = DEFAULT_NODE_LIMIT
    if node_limit is not None:
        if node_limit < 1:
            raise ValueError(f"bin packing: node_limit must be >= 1, got {node_limit!r}")
        result = _branch_and_bound(s, c, eps, float("inf"), node_limit)
        if result is _TIMEOUT:
            raise BinPackingTimeout(
                f"bin packing of {s.size} chunks into {c.size} UAVs undecided after {node_limit} search nodes"
            )
        return result  # type: ignore[return-value]
    deadline = time.monotonic() + time_limit_s
    result = _branch_and_bound(s, c, eps, deadline)
    if result is not _TIMEOUT:
        return result  # type: ignore[return-value]
    left = deadline - time.monotonic()
    milp = _milp(s, c, eps, max(left, 0.1))
    if milp is _TIMEOUT:
        raise BinPackingTimeout(
            f"bin packing of {s.size} chunks into {c.size} UAVs undecided after {time_limit_s:g} s"
        )
    return milp  # type: ignore[return-value]


_TIMEOUT = object()


def _branch_and_bound(s: np.ndarray, c: np.ndarray, eps: float, deadline: float,
                      node_limit: int | None = None) -> object:
    order = sorted(range(s.size), key=lambda i: (-s[i], i))
    items = [float(s[i]) for i in order]
    suffix = np.concatenate([np.cumsum(items[::-1])[::-1], [0.0]])
    room = [float(x) for x in c]
    assign = [-1] * len(items)
    failed: set[tuple] = set()
    scale = 1.0 / max(eps, 1e-300)
    counter = [0]

    def key(k: int) -> tuple:
        return (k, tuple(sorted(round(r * scale) for r in room)))

    def rec(k: int) -> bool | None:
        if k == len(items):
            return True
        counter[0] += 1
        if node_limit is not None and counter[0] > node_limit:
            return None
        if counter[0] % 256 == 0 and time.monotonic() > deadline:
            return None
        usable = sum(r for r in room if r + eps >= items[-1])
        if usable + eps * len(items) < suffix[k]:
            return False
        state = key(k)
        if state in failed:
            return False
        tried: set[int] = set()
        size = items[k]
        for j in sorted(range(len(room)), key=lambda j: (-room[j], j)):
            if size > room[j] + eps:
                break
            sig = round(room[j] * scale)
            if sig in tried:
                continue
            tried.add(sig)
            room[j] -= size
            assign[k] = j
            res = rec(k + 1)
            room[j] += size
            if res is None:
                return None
            if res:
                return True
        failed.add(state)
        return False

    res = rec(0)
    if res is None:
        return _TIMEOUT
    if not res:
        return None
    out = [-1] * s.size
    for k, i in enumerate(order):
        out[i] = assign[k]
    return tuple(out)


def _milp(s: np.ndarray, c: np.ndarray, eps: float, time_limit: float) -> object:
    from scipy.optimize import Bounds, LinearConstraint, milp

    n, m = s.size, c.size
    # x[i, j] = 1 when item i goes to bin j; variables flattened row-major.
    a_item = np.kron(np.eye(n), np.ones((1, m)))
    a_bin = np.zeros((m, n * m))
    for i in range(n):
        a_bin[:, i * m:(i + 1) * m] += np.eye(m) * s[i]
    cons = [LinearConstraint(a_item, 1, 1), LinearConstraint(a_bin, -np.inf, c + eps)]
    res = milp(
        np.zeros(n * m), constraints=cons, integrality=np.ones(n * m), bounds=Bounds(0, 1),
        options={"time_limit": time_limit},
    )
    if res.status == 0 and res.x is not None:
        x = res.x.reshape(n, m)
        return tuple(int(np.argmax(x[i])) for i in range(n))
    if res.status == 2:
        return None
    return _TIMEOUT
