"""env.structures: a structure drawn per reset, its assets built once and pooled (LRU, by content hash)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from aerial_print_env.config import ConfigError, load_config
from aerial_print_env.envs.single import AerialPrintEnv
from aerial_print_env.envs.small_world import small_world_kwargs
from aerial_print_env.envs.structures import Structure, StructurePool, draw_structure
from aerial_print_env.envs.vector import AerialPrintVectorEnv

#: a lighter slicing (one wall, no infill) so the tests' structures build fast; the pipeline is the same
LIGHT = {"slicer": {"walls": 1, "infill_density": 0.0}}
FAMILIES = ["family:wall", "family:tower", "family:dome"]


def make(tmp_path, structures=FAMILIES, **env) -> AerialPrintEnv:
    return AerialPrintEnv(overrides=LIGHT, structures=structures, cache_dir=str(tmp_path),
                          max_episode_s=env.pop("max_episode_s", 0.5), **env)


def test_same_seed_same_structure_chunk_and_start(tmp_path) -> None:
    a = make(tmp_path / "a", start="segment")
    b = make(tmp_path / "b", start="segment")
    seen = set()
    for seed in (0, 1, 2):
        oa, ia = a.reset(seed=seed)
        ob, ib = b.reset(seed=seed)
        assert ia["structure"] == ib["structure"] and ia["chunk"] == ib["chunk"] and ia["segment"] == ib["segment"]
        assert np.array_equal(oa, ob)
        seen.add(ia["structure"]["key"])
    assert len(seen) > 1  # the draws differ between seeds
    info = a.reset(seed=0)[1]["structure"]
    assert info["entry"].startswith("family:") and info["family"] == info["entry"][len("family:"):]
    assert info["params"] and len(info["key"]) == 24


def test_draws_cover_the_entries_and_variants_repeat() -> None:
    cfg = load_config(None, {"env": {"structures": ["box", "family:wall"], "structure_variants": 3}})
    draws = [draw_structure(cfg, np.random.default_rng(s)) for s in range(60)]
    assert {d.entry for d in draws} == {"box", "family:wall"}
    walls = {d for d in draws if d.family == "wall"}
    assert len(walls) == 3  # three fixed variants, each with its own dimensions
    assert all(d.params == () for d in draws if d.entry == "box")


def test_cached_reset_does_not_rebuild_and_disk_serves_a_new_env(tmp_path) -> None:
    env = make(tmp_path)
    obs0, info0 = env.reset(seed=3)
    assert env.pool.builds == 1
    for _ in range(3):
        obs, info = env.reset(seed=3)
        assert env.pool.builds == 1 and info["structure"] == info0["structure"]
        assert np.array_equal(obs, obs0)
    fresh = make(tmp_path)  # the same cache folder: the structure's file, with its track
    obs, info = fresh.reset(seed=3)
    assert fresh.pool.builds == 0 and fresh.pool.loads == 1
    assert np.array_equal(obs, obs0) and info["structure"] == info0["structure"]


def test_pool_is_bounded_and_evicts_the_least_recently_used(tmp_path) -> None:
    cfg = load_config(None, {**LIGHT, "env": {"structures": ["family:wall"], "cache_dir": str(tmp_path)}})
    pool = StructurePool(cfg, size=2, use_disk=False)
    s = [Structure("family:wall", (("length", 0.15 + 0.01 * i), ("thickness", 0.02), ("height", 0.04),
                                   ("yaw_deg", 0.0))) for i in range(3)]
    a0 = pool.get(s[0])
    pool.get(s[1])
    assert pool.get(s[0]) is a0 and pool.builds == 2  # s[0] now most recently used
    pool.get(s[2])  # evicts s[1]
    assert len(pool) == 2 and pool.builds == 3
    assert pool.get(s[0]) is a0 and pool.builds == 3
    pool.get(s[1])
    assert pool.builds == 4 and len(pool) == 2


def test_the_key_follows_the_content(tmp_path) -> None:
    base = {"env": {"structures": ["family:wall"], "cache_dir": str(tmp_path)}}
    s = Structure("family:wall", (("length", 0.2), ("thickness", 0.02), ("height", 0.05), ("yaw_deg", 0.0)))
    k1 = StructurePool(load_config(None, {**LIGHT, **base}), use_disk=False).key(s)[0]
    k2 = StructurePool(load_config(None, {**LIGHT, **base}), use_disk=False).key(s)[0]
    k3 = StructurePool(load_config(None, {"slicer": {"walls": 1, "infill_density": 0.5}, **base}),
                       use_disk=False).key(s)[0]
    other = Structure("family:wall", (("length", 0.21), ("thickness", 0.02), ("height", 0.05), ("yaw_deg", 0.0)))
    k4 = StructurePool(load_config(None, {**LIGHT, **base}), use_disk=False).key(other)[0]
    assert k1 == k2 and len({k1, k3, k4}) == 3


@pytest.mark.parametrize(("structures", "message"), [
    (["family:igloo"], r"env.structures\[0\]' = 'family:igloo' names no structure family"),
    (["box", "box"], r"env.structures\[1\]' = 'box' is listed twice"),
    ([""], r"env.structures\[0\]' must be a built-in name"),
    (["pyramid"], r"env.structures\[0\]' = 'pyramid' is no built-in mesh"),
    (["family:wall", "/nowhere/part.stl"], r"env.structures\[1\]' = '/nowhere/part.stl': mesh file not found"),
])
def test_bad_entries_are_refused(tmp_path, structures, message) -> None:
    with pytest.raises(ConfigError, match=message):
        make(tmp_path, structures=structures)


def test_structures_exclude_one_plan_and_a_fixed_chunk(tmp_path) -> None:
    with pytest.raises(ConfigError, match="keyword 'plan' gives one plan"):
        AerialPrintEnv(**small_world_kwargs(env={"structures": ["family:wall"], "cache_dir": str(tmp_path)}))
    with pytest.raises(ConfigError, match="leave env.chunk at -1"):
        make(tmp_path, chunk=0)
    with pytest.raises(ConfigError, match="single env only"):
        AerialPrintVectorEnv(2, overrides=LIGHT, structures=["family:wall"], cache_dir=str(tmp_path))


def test_a_mesh_file_entry(tmp_path) -> None:
    box = trimesh.creation.box((0.12, 0.05, 0.03))
    box.apply_translation((0.0, 0.0, 0.015))
    path = tmp_path / "block.stl"
    box.export(path)
    env = make(tmp_path, structures=[str(path)])
    _, info = env.reset(seed=0)
    assert info["structure"] == {"entry": str(path), "family": None, "params": {}, "key": env.assets.key}
    assert env.assets.plan.chunks[0].mesh.volume == pytest.approx(box.volume, rel=1e-6)


def test_an_episode_on_a_drawn_structure(tmp_path) -> None:
    env = make(tmp_path, start="layer", max_episode_s=1.0)
    for seed in (0, 1):
        env.reset(seed=seed)
        steps, done = 0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample() * 0.1)
            assert np.all(np.isfinite(obs)) and np.isfinite(reward)
            steps, done = steps + 1, terminated or truncated
        assert truncated and not info["failure"] and steps == 50
        assert info["metrics"]["beads"] > 0 and info["metrics"]["crashes"] == 0


def test_gymnasium_env_checker_with_structures(tmp_path) -> None:
    from gymnasium.utils.env_checker import check_env

    check_env(make(tmp_path, start="segment"), skip_render_check=True)


def test_only_the_drawn_chunks_tracks_are_built(tmp_path) -> None:
    # small tanks cut a structure into several chunks; an episode needs its own chunk's track alone
    env = AerialPrintEnv(overrides={**LIGHT, "fleet": {"count": 8, "capacity_l": [0.12]}},
                         structures=["family:wall"], structure_variants=1, cache_dir=str(tmp_path),
                         max_episode_s=0.3, start="layer")
    _, info = env.reset(seed=4)
    chunks = {c.id for c in env.assets.plan.chunks}
    assert len(chunks) > 1 and env.assets.tracks.built == 1  # its own chunk's track alone
    while not any(env.step(np.zeros(6))[2:4]):
        pass
    seen = {info["chunk"]}
    for seed in range(5, 12):  # one variant: the same structure, other chunks
        _, info = env.reset(seed=seed)
        seen.add(info["chunk"])
        assert env.assets.tracks.built == len(seen) and env.pool.builds == 1  # each chunk's once
    assert len(seen) > 1


def _cached_file(tmp_path):
    files = list((tmp_path / "structures").glob("assets-*.pkl"))
    assert len(files) == 1
    return files[0]


@pytest.mark.parametrize("damage", ["flip", "truncate", "foreign"])
def test_a_broken_cache_file_is_rebuilt(tmp_path, damage: str) -> None:
    """A corrupt, truncated or foreign file in the structure cache costs a rebuild, never an error."""
    import pickle

    env = make(tmp_path)
    obs0, _ = env.reset(seed=3)
    path = _cached_file(tmp_path)
    data = bytearray(path.read_bytes())
    if damage == "flip":
        for k in range(16, len(data), max(1, len(data) // 50)):
            data[k] ^= 0xA5
    elif damage == "truncate":
        data = data[: len(data) // 3]
    else:
        data = bytearray(pickle.dumps({"not": "assets"}))
    path.write_bytes(bytes(data))
    fresh = make(tmp_path)
    obs, _ = fresh.reset(seed=3)
    assert fresh.pool.builds == 1 and np.array_equal(obs, obs0)


def test_a_read_only_cache_only_costs_time(tmp_path, monkeypatch) -> None:
    import os
    import pathlib

    env = make(tmp_path)
    env.reset(seed=3)
    _cached_file(tmp_path)

    def refused(*args, **kwargs):
        raise PermissionError(13, "Permission denied (a read-only cache)")

    with monkeypatch.context() as m:  # as a read-only file (root ignores file modes, so the calls are refused)
        m.setattr(os, "utime", refused)
        m.setattr(pathlib.Path, "touch", refused)
        fresh = make(tmp_path)
        fresh.reset(seed=3)
    assert fresh.pool.loads == 1


def test_loaded_assets_use_their_own_cache_folder(tmp_path) -> None:
    """A cache copied elsewhere reads and writes its tracks there, not in the builder's folder."""
    import shutil

    make(tmp_path / "a").reset(seed=3)
    shutil.copytree(tmp_path / "a", tmp_path / "b")
    moved = make(tmp_path / "b")
    moved.reset(seed=3)
    assert moved.pool.loads == 1
    assert moved.assets.tracks.folder == (tmp_path / "b" / "tracks")


def test_the_key_covers_the_track_version(tmp_path, monkeypatch) -> None:
    from aerial_print_env.envs import structures

    cfg = load_config(None, {**LIGHT, "env": {"structures": ["family:wall"]}})
    mesh = structures.structure_mesh(draw_structure(cfg, np.random.default_rng(0)), cfg)
    before = structures.structure_key(mesh, cfg)
    monkeypatch.setattr(structures, "TRACK_VERSION", structures.TRACK_VERSION + 1)
    assert structures.structure_key(mesh, cfg) != before
