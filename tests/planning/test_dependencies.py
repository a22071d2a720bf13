"""The rests-on DAG from cut faces: known graphs come out exactly; bad plans fail loudly."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.geometry.plan import Plane
from aerial_print_env.planning import PlanningError, build_dependency_graph, check_print_order
from aerial_print_env.planning.dependencies import print_order

from .conftest import Z_UP, block_row, box, leaf, node, plan_from_tree, slab_stack, tower_grid


@pytest.mark.parametrize("n", [2, 3, 6])
def test_slab_stack_is_a_chain(n: int) -> None:
    g = build_dependency_graph(slab_stack(n))
    assert set(g.edges) == {(i, i + 1) for i in range(n - 1)}
    assert [g.nodes[i]["ground"] for i in range(n)] == [True] + [False] * (n - 1)


@pytest.mark.parametrize("n", [1, 2, 5])
def test_row_of_blocks_has_no_edges(n: int) -> None:
    g = build_dependency_graph(block_row(n))
    assert set(g.nodes) == set(range(n))
    assert g.number_of_edges() == 0
    assert all(g.nodes[i]["ground"] for i in range(n))


@settings(max_examples=12, deadline=None)
@given(st.integers(1, 3), st.integers(1, 3), st.integers(1, 3), st.floats(0.25, 3.0))
def test_tower_grid_edges_exactly(nx_: int, ny: int, levels: int, spacing: float) -> None:
    plan = tower_grid(nx_, ny, levels, spacing)
    g = build_dependency_graph(plan)
    towers = nx_ * ny
    expected = {(lev * towers + t, (lev + 1) * towers + t) for lev in range(levels - 1) for t in range(towers)}
    assert set(g.edges) == expected
    check_print_order(g, print_order(plan))


def test_overlap_comes_from_faces_not_bounding_boxes() -> None:
    """B sits on block D in the notch of an L-shaped chunk A: B's box overlaps A's, its faces do not."""
    arm1, arm2 = box((0, 0, 0), (2, 1, 1)), box((0, 1, 0), (1, 2, 1))
    a = trimesh.boolean.union([arm1, arm2], engine="manifold")
    d = box((1.1, 1.1, 0), (2, 2, 1))
    b = box((1.1, 1.1, 1), (2, 2, 2))
    tree = node(Plane(Z_UP, (0, 0, 1)), (leaf(0), leaf(1)), (leaf(2),))
    g = build_dependency_graph(plan_from_tree(tree, {0: a, 1: d, 2: b}))
    assert set(g.edges) == {(1, 2)}
    assert g.edges[1, 2]["area"] == pytest.approx(0.81)


def test_overlap_area_of_partly_covering_chunk() -> None:
    lower, upper = box((0, 0, 0), (1, 1, 0.5)), box((0.5, 0, 0.5), (1.5, 1, 1))
    ground_piece = box((1.0, 0, 0), (1.5, 1, 0.5))  # carries the overhang of the upper chunk
    tree = node(Plane(Z_UP, (0, 0, 0.5)), (leaf(0), leaf(1)), (leaf(2),))
    g = build_dependency_graph(plan_from_tree(tree, {0: lower, 1: ground_piece, 2: upper}))
    assert set(g.edges) == {(0, 2), (1, 2)}
    assert g.edges[0, 2]["area"] == pytest.approx(0.5)
    assert g.edges[1, 2]["area"] == pytest.approx(0.5)


def test_tilted_cut_chunk_touching_ground_still_rests_on_the_cut() -> None:
    n = np.array([np.sin(np.radians(30)), 0.0, np.cos(np.radians(30))])
    plane = Plane(tuple(n), (0.5, 0.5, 0.25))
    whole = box((0, 0, 0), (1, 1, 0.5))
    below = whole.slice_plane(plane.point, -n, cap=True)
    above = whole.slice_plane(plane.point, n, cap=True)
    g = build_dependency_graph(plan_from_tree(node(plane, (leaf(0),), (leaf(1),)), {0: below, 1: above}))
    assert g.nodes[0]["ground"] and g.nodes[1]["ground"]
    assert set(g.edges) == {(0, 1)}
    section, _ = whole.section(plane_normal=n, plane_origin=plane.point).to_2D()
    assert g.edges[0, 1]["area"] == pytest.approx(section.area, rel=1e-6)


def test_in_order_breaking_a_dependency_fails_loudly() -> None:
    """A cut with a downward normal puts the upper chunk on the negative side, printed first."""
    top, bottom = box((0, 0, 0.1), (1, 1, 0.2)), box((0, 0, 0), (1, 1, 0.1))
    tree = node(Plane((0, 0, -1), (0, 0, 0.1)), (leaf(0),), (leaf(1),))
    plan = plan_from_tree(tree, {0: top, 1: bottom})
    g = build_dependency_graph(plan)
    assert set(g.edges) == {(1, 0)}
    with pytest.raises(PlanningError, match="prints chunk 0 before chunk 1"):
        check_print_order(g, print_order(plan))


def test_floating_chunk_is_refused() -> None:
    low, high = box((0, 0, 0), (1, 1, 0.1)), box((0, 0, 0.2), (1, 1, 0.3))
    tree = node(Plane(Z_UP, (0, 0, 0.15)), (leaf(0),), (leaf(1),))
    with pytest.raises(PlanningError, match=r"chunk\(s\) \[1\] rest on neither"):
        build_dependency_graph(plan_from_tree(tree, {0: low, 1: high}))


def test_cycle_and_incomplete_order_are_refused() -> None:
    import networkx as nx

    g = nx.DiGraph([(0, 1), (1, 0)])
    with pytest.raises(PlanningError, match="cycle"):
        check_print_order(g, [0, 1])
    with pytest.raises(PlanningError, match="once each"):
        check_print_order(nx.DiGraph([(0, 1)]), [0])
