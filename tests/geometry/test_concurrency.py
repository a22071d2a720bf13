"""The chunker's schedule-aware term: leaves printable at once given the separation distance."""

from __future__ import annotations

import math
from pathlib import Path

import manifold3d
import networkx as nx
import numpy as np
import pytest
import shapely

from aerial_print_env.config import FleetConfig, SearchConfig, load_config
from aerial_print_env.geometry import builtin_mesh, chunk_mesh
from aerial_print_env.geometry.concurrency import ConcurrencyModel, greedy_independent_set
from aerial_print_env.geometry.cut import Piece
from aerial_print_env.planning.dependencies import build_dependency_graph
from aerial_print_env.geometry.separation import separation

SHELTER = Path(__file__).resolve().parents[2] / "configs" / "shelter.yaml"


def _block(x: float, y: float = 0.0, z: float = 0.0) -> Piece:
    return Piece.of(manifold3d.Manifold.cube((0.2, 0.2, 0.2)).translate((x, y, z)))


def test_independent_set_of_a_path_and_a_clique() -> None:
    path = np.zeros((5, 5), dtype=bool)
    for i in range(4):
        path[i, i + 1] = path[i + 1, i] = True
    assert greedy_independent_set(path) == [0, 2, 4]
    clique = ~np.eye(4, dtype=bool)
    assert len(greedy_independent_set(clique)) == 1


def test_blocks_count_by_their_gaps() -> None:
    row = [_block(x) for x in (0.0, 0.3, 0.6, 0.9)]  # 0.1 m gaps
    assert ConcurrencyModel(1.0, 0.05, 4).concurrent(row) == 4
    assert ConcurrencyModel(1.0, 0.15, 4).concurrent(row) == 2  # neighbours conflict: every other one
    assert ConcurrencyModel(1.0, 5.0, 4).concurrent(row) == 1


def test_ground_scope_counts_only_ground_leaves() -> None:
    pieces = [_block(0.0), _block(1.0), _block(2.0, z=0.5)]
    assert ConcurrencyModel(1.0, 0.5, 3, scope="all").concurrent(pieces) == 3
    assert ConcurrencyModel(1.0, 0.5, 3, scope="ground").concurrent(pieces) == 2


def test_term_falls_as_concurrency_rises_and_is_off_at_weight_zero() -> None:
    model = ConcurrencyModel(0.5, 1.0, 4)
    assert model.term(1) == pytest.approx(0.375)
    assert model.term(4) == 0.0 and model.term(6) == 0.0
    assert ConcurrencyModel(0.0, 1.0, 4).term(1) == 0.0


@pytest.mark.parametrize("kwargs, message", [
    ({"separation": 0.0}, "separation distance must be > 0 m, got 0.0"),
    ({"target": 0}, "expected number of chunks must be >= 1, got 0"),
    ({"scope": "roof"}, "concurrency scope must be one of ['all', 'ground'], got 'roof'"),
])
def test_bad_arguments_are_named(kwargs: dict, message: str) -> None:
    args = {"weight": 1.0, "separation": 1.0, "target": 2, **kwargs}
    with pytest.raises(ValueError) as err:
        ConcurrencyModel(**args)
    assert message in str(err.value)


def test_off_by_default(dome_plan) -> None:
    """The default search adds no schedule term: the dome plan's cost is its plain CV."""
    assert SearchConfig().weight_concurrency == 0.0
    assert dome_plan.cost == pytest.approx(dome_plan.cv, abs=1e-12)


def test_the_term_needs_a_separation(dome) -> None:
    from aerial_print_env.geometry.meshes import to_manifold
    from aerial_print_env.geometry.search import beam_search

    with pytest.raises(ValueError, match="needs a separation distance > 0 m"):
        beam_search(to_manifold(dome), FleetConfig(), SearchConfig(weight_concurrency=0.5))


def _printable_at_once(plan, distance: float, ground_only: bool = False) -> int:
    chunks = [c for c in plan.chunks if c.on_ground or not ground_only]
    hulls = np.array([shapely.MultiPoint(c.mesh.vertices[:, :2]).convex_hull for c in chunks], dtype=object)
    conflict = shapely.distance(hulls[:, None], hulls[None, :]) < distance
    np.fill_diagonal(conflict, False)
    return len(greedy_independent_set(conflict))


@pytest.mark.slow
def test_schedule_aware_search_gives_the_shelter_a_shallower_dag() -> None:
    """configs/shelter.yaml in one chunk per tank (term on, weight 0.3) against the same search with the
    term off: as many chunks stand D apart, and the rests-on DAG's longest chain is much shorter
    (measured: 18 chunks against 30)."""
    per_tank = {"max_chunk_volume_l": 0.0}
    aware_cfg = load_config(SHELTER, overrides={"search": {**per_tank, "weight_concurrency": 0.3}})
    plain_cfg = load_config(SHELTER, overrides={"search": {**per_tank, "weight_concurrency": 0.0}})
    mesh = builtin_mesh("shelter")
    distance = separation(aware_cfg.fleet, math.radians(45), aware_cfg.schedule.max_body_tilt_deg).distance
    aware, plain = chunk_mesh(mesh, aware_cfg), chunk_mesh(mesh, plain_cfg)
    assert _printable_at_once(aware, distance) >= _printable_at_once(plain, distance)
    chain = [nx.dag_longest_path_length(build_dependency_graph(p)) + 1 for p in (aware, plain)]
    assert chain[0] < 0.8 * chain[1]
    assert sum(c.volume_m3 for c in aware.chunks) == pytest.approx(mesh.volume, rel=1e-6)
    assert max(c.volume_m3 for c in aware.chunks) <= max(aware_cfg.fleet.capacities_m3) * (1 + 1e-9)
