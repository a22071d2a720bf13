"""envs.sim_shelf: the idle chunk simulators that a reset takes from and gives back to."""

from __future__ import annotations

import pytest

from aerial_print_env.envs.sim_shelf import SimShelf


class Sim:
    def __init__(self, name: str) -> None:
        self.name, self.closed = name, False

    def close(self) -> None:
        self.closed = True


def entry(name: str) -> tuple:
    return (Sim(name), {}, None)


def test_take_gives_back_what_was_shelved_for_that_key_and_nothing_for_another() -> None:
    shelf = SimShelf()
    a = entry("a")
    shelf.put(0, a)
    assert shelf.take(1) is None and len(shelf) == 1
    assert shelf.take(0) is a and shelf.take(0) is None and len(shelf) == 0


def test_uncapped_keeps_every_one_and_capped_closes_the_extras() -> None:
    shelf, capped = SimShelf(), SimShelf(per_key=1)
    es = [entry(str(i)) for i in range(3)]
    for e in es:
        shelf.put(0, e)
    assert len(shelf) == 3 and not any(e[0].closed for e in es)
    cs = [entry(str(i)) for i in range(3)]
    for e in cs:
        capped.put(0, e)
    assert len(capped) == 1 and [e[0].closed for e in cs] == [False, True, True]
    with pytest.raises(ValueError, match="per_key"):
        SimShelf(per_key=-1)


def test_lanes_that_take_before_they_build_hold_only_what_they_fly_at_once() -> None:
    """Lanes that move to the chunk another has just left share its simulator: three lanes over four
    chunks, never two on one chunk, build four simulators, not one per lane and chunk (twelve)."""
    shelf, built, held = SimShelf(), [], {0: None, 1: None, 2: None}
    moves = [(0, 0), (1, 1), (2, 2), (0, 3), (1, 0), (2, 1), (0, 2), (1, 3), (2, 0), (0, 1)]
    for lane, chunk in moves:
        if held[lane] is not None:
            shelf.put(*held[lane])
        e = shelf.take(chunk)
        if e is None:
            e = entry(f"{chunk}/{len(built)}")
            built.append(e)
        held[lane] = (chunk, e)
    assert len(built) == 4
    # a lane on a chunk already flown by another takes that one: two lanes at once on a chunk build one more
    shelf.put(*held[2])
    held[2] = (1, shelf.take(1) or entry("1/extra"))
    assert held[2][1][0].name == "1/extra"  # chunk 1 is lane 0's now: none idle
    shelf.evict(lambda key: key == 2)
    assert [e[0].closed for e in built] == [False, False, True, False]  # chunk 2's idle one, closed
    shelf.close()
    assert len(shelf) == 0 and all(e[0].closed for e in built if e not in [h[1] for h in held.values()])
