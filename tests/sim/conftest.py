"""Small worlds for the simulator tests: the tiny two-chunk slab of ``envs.small_world``."""

from __future__ import annotations

import pytest

from aerial_print_env.config import Config, load_config
from aerial_print_env.config.schema import merge
from aerial_print_env.envs.small_world import SMALL_OVERRIDES, stacked_plan
from aerial_print_env.geometry.plan import ChunkPlan


def small_config(**overrides: object) -> Config:
    return load_config(overrides=merge(SMALL_OVERRIDES, dict(overrides)))


@pytest.fixture(scope="session")
def plan() -> ChunkPlan:
    return stacked_plan()


@pytest.fixture(scope="session")
def config() -> Config:
    return small_config()
