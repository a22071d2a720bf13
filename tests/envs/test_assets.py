"""The asset cache: built once, found again in memory and on disk, keyed by content."""

from __future__ import annotations

import pytest

from aerial_print_env.config.schema import merge
from aerial_print_env.envs import assets as A
from aerial_print_env.envs.small_world import SMALL_OVERRIDES, stacked_plan
from aerial_print_env.config import load_config


def cfg(tmp, **over):
    return load_config(overrides=merge(SMALL_OVERRIDES, merge({"env": {"cache_dir": str(tmp)}}, over)))


def test_built_once_then_cached(tmp_path, monkeypatch) -> None:
    plan = stacked_plan()
    A._MEMORY.clear()
    first = A.build_assets(cfg(tmp_path), plan)
    assert len(list(tmp_path.glob("assets-*.pkl"))) == 1
    A._MEMORY.clear()
    import aerial_print_env.slicing as slicing

    def boom(*a, **k):
        raise AssertionError("sliced again")

    monkeypatch.setattr(slicing, "slice_chunk", boom)
    again = A.build_assets(cfg(tmp_path), plan)  # from disk
    assert again.key == first.key and set(again.tracks) == {0, 1}
    assert A.build_assets(cfg(tmp_path), plan) is again  # from memory


def test_key_follows_content(tmp_path) -> None:
    plan = stacked_plan()
    base = A.assets_key(cfg(tmp_path), plan)
    assert A.assets_key(cfg(tmp_path, scenario={"arm_mode": "passive"}), plan) == base
    assert A.assets_key(cfg(tmp_path, scenario={"arm_mode": "actuated"}), plan) != base  # the arm follows the axis
    assert A.assets_key(cfg(tmp_path, env={"reward_progress": 2.0}), plan) == base
    assert A.assets_key(cfg(tmp_path, slicer={"bead_width": 0.012}), plan) != base
    assert A.assets_key(cfg(tmp_path), stacked_plan((0.1, 0.08, 0.018))) != base
    assert A.assets_key(cfg(tmp_path, flight={"controller_rate_hz": 250.0}), plan) != base


def test_cache_folder_choice(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("AERIAL_PRINT_CACHE", str(tmp_path / "env"))
    assert A.cache_dir(load_config()) == tmp_path / "env"
    assert A.cache_dir(cfg(tmp_path)) == tmp_path


def test_old_files_are_pruned(tmp_path) -> None:
    for i in range(7):
        (tmp_path / f"assets-{i}.pkl").write_bytes(b"x")
    A._prune(tmp_path, keep=4)
    assert len(list(tmp_path.glob("assets-*.pkl"))) == 4


def test_missing_toolpath_is_refused(tmp_path) -> None:
    plan = stacked_plan()
    a = A.build_assets(cfg(tmp_path), plan)
    with pytest.raises(ValueError, match="no toolpath for chunks"):
        A.build_assets(cfg(tmp_path), plan, toolpaths={0: a.toolpaths[0]})
