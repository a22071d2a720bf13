"""Shared fixtures of the geometry tests: built-in meshes and one dome plan computed once."""

from __future__ import annotations

import pytest

from aerial_print_env.config import Config, FleetConfig
from aerial_print_env.geometry import builtin_mesh, chunk_mesh


@pytest.fixture(scope="session")
def dome():
    return builtin_mesh("dome")


@pytest.fixture(scope="session")
def dome_plan(dome):
    """The paper's case with default settings: the dome for 8 UAVs carrying 4 L each."""
    return chunk_mesh(dome, Config(fleet=FleetConfig.uniform(8, 4.0)))


@pytest.fixture(scope="session")
def arch_plan():
    """A non-convex case where cuts leave several pieces on one side."""
    return chunk_mesh(builtin_mesh("arch"), Config(fleet=FleetConfig.uniform(6, 6.0)))
