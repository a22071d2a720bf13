"""Small environments for the env tests: the tiny two-chunk slab, two UAVs, short episodes."""

from __future__ import annotations

import pytest

from aerial_print_env.envs.small_world import small_world_kwargs


@pytest.fixture(scope="session")
def cache(tmp_path_factory: pytest.TempPathFactory) -> str:
    return str(tmp_path_factory.mktemp("cache"))


@pytest.fixture()
def kwargs(cache: str):
    """A factory of small-world keywords with the session's cache folder."""

    def make(**env: object) -> dict:
        return small_world_kwargs(env={"cache_dir": cache, **env})

    return make
