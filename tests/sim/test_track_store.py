"""Print tracks per chunk, built on first use and cached on disk: the same rows as print_track, no track in memory."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from aerial_print_env.sim.references import print_track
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
