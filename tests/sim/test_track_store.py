"""Print tracks per chunk, built on first use and cached on disk: the same rows as print_track, no track in memory."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from aerial_print_env.sim.references import print_track, print_track_rows, print_track_top
from aerial_print_env.sim.track_store import TrackStore, TrackSummary, track_key
from aerial_print_env.slicing.plan_slicer import slice_chunks

from .conftest import small_config


@pytest.fixture(scope="module")
def toolpaths(plan):
    return slice_chunks(plan, small_config().slicer)


def test_store_builds_once_then_loads_the_same_rows(toolpaths, tmp_path) -> None:
    cfg = small_config()
    store = TrackStore(toolpaths, cfg, 0.01, tmp_path)
    first = {cid: store[cid].rows.copy() for cid in store}
    assert store.built == len(toolpaths) and store.loaded == 0
    for cid, tp in toolpaths.items():
        assert np.array_equal(first[cid], print_track(tp, cfg, 0.01, chunk=cid).rows)
    again = TrackStore(toolpaths, cfg, 0.01, tmp_path)  # a new process: everything from disk
    for cid in again:
        assert np.array_equal(again[cid].rows, first[cid])
    assert again.built == 0 and again.loaded == len(toolpaths)


def test_summaries_come_from_disk_without_the_track(toolpaths, tmp_path) -> None:
    cfg = small_config()
    TrackStore(toolpaths, cfg, 0.01, tmp_path).warm()
    store = TrackStore(toolpaths, cfg, 0.01, tmp_path)
    got = {cid: store.summary(cid) for cid in store}
    assert store.built == 0 and store.loaded == 0
    for cid, s in got.items():
        assert s == TrackSummary.of(print_track(toolpaths[cid], cfg, 0.01))


def test_store_keeps_few_tracks_and_pickles_none(toolpaths, tmp_path) -> None:
    store = TrackStore(toolpaths, small_config(), 0.01, tmp_path, keep=1)
    for cid in store:
        store[cid]
    assert len(store._recent) == 1
    assert len(pickle.dumps(store)) < sum(store[c].rows.nbytes for c in store) / 4
    assert pickle.loads(pickle.dumps(store))._recent == {}


def test_key_follows_what_shapes_the_track(toolpaths) -> None:
    tp = toolpaths[0]
    base = track_key(tp, small_config(), 0.01)
    assert track_key(tp, small_config(), 0.01) == base
    assert track_key(tp, small_config(), 0.005) != base
    assert track_key(tp, small_config(flight={"approach_height": 0.4}), 0.01) != base
    assert track_key(toolpaths[1], small_config(), 0.01) != base


@pytest.mark.parametrize("arm", [{}, {"tilt": 0.4}, {"mode": "passive", "tilt": -0.3}])
def test_rows_and_top_without_the_track(toolpaths, arm) -> None:
    """The mission's setup needs every chunk's length and highest point: from the toolpath, in
    milliseconds, the exact row count, and a top that is exact for the default arm and a bound otherwise."""
    cfg = small_config(fleet={"arm": arm}) if arm else small_config()
    for cid, tp in toolpaths.items():
        s = TrackSummary.of(print_track(tp, cfg, 0.01, chunk=cid))
        assert print_track_rows(tp, cfg, 0.01, chunk=cid) == s.rows
        top = print_track_top(tp, cfg)
        assert top == s.top if not arm else top >= s.top - 1e-6


def test_a_mission_on_a_store_builds_no_track_until_a_chunk_is_near(plan, toolpaths, tmp_path) -> None:
    """Setup is short for any plan size: the fleet's start builds only the tracks of the chunks
    that start first, and the wake times are those of tracks at hand (the same phases, the same ticks)."""
    from aerial_print_env.envs.assets import build_assets
    from aerial_print_env.sim.mission import Mission
    from aerial_print_env.sim.references import TrackPool

    from dataclasses import replace

    cfg = small_config(env={"cache_dir": str(tmp_path)})
    a = build_assets(cfg, plan)
    # the second chunk scheduled two minutes later: its track is not needed at the start
    slots = tuple(replace(s, **{k: getattr(s, k) + (120.0 if s.chunk_id == 1 else 0.0)
                                for k in ("depart_s", "start_s", "end_s", "return_s")}) for s in a.graph.schedule.slots)
    graph = replace(a.graph, schedule=replace(a.graph.schedule, slots=slots))
    store = TrackStore(a.toolpaths, cfg, 0.01, None)
    lazy = Mission(cfg, graph, TrackPool(), store, 0.01)
    assert store.built == 0
    eager = Mission(cfg, graph, TrackPool(), {cid: print_track(tp, cfg, 0.01, chunk=cid)
                                                for cid, tp in a.toolpaths.items()}, 0.01)
    np.testing.assert_array_equal(lazy.cruise_z, eager.cruise_z)
    events = {"lazy": [], "eager": []}
    tick = 0
    while not (lazy.all_done and eager.all_done) and tick < 200_000:
        tick += 2
        for name, m in (("lazy", lazy), ("eager", eager)):
            events[name] += [(tick, *e) for e in m.update(tick, tick * 0.01)]
        if tick == 2:  # the chunks whose bound wakes their UAV at once, no others
            first = [s.chunk_id for s in graph.schedule.slots if s.start_s - lazy.transit_bound(s.chunk_id) <= 0.02]
            assert store.built == len(first) == 1
        assert store.built <= len(store)
    assert events["lazy"] == events["eager"] and lazy.all_done and store.built == len(store)
