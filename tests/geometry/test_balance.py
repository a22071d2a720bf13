"""The balancing pass on hand-built BSP trees: cuts slid along their normals for equal chunks,
with the normals and each side's count of connected pieces kept."""

import math

import manifold3d
import numpy as np
import pytest

from aerial_print_env.config import Config, FleetConfig, SearchConfig
from aerial_print_env.geometry import builtin_mesh, chunk_mesh
from aerial_print_env.geometry.balance import balance_tree
from aerial_print_env.geometry.cost import coefficient_of_variation
from aerial_print_env.geometry.cut import Piece, cut_solid
from aerial_print_env.geometry.plan import Plane
from aerial_print_env.geometry.procedural import procedural_mesh
from aerial_print_env.geometry.tree import Tree, TreeNode

TILTED = np.array([0.0, math.sin(math.radians(30)), math.cos(math.radians(30))])
UP = np.array([0.0, 0.0, 1.0])


def _split(piece: Piece, n: np.ndarray, offset: float):
    cut = cut_solid(piece.solid, n, offset)
    assert cut.ok
    return Plane(tuple(n), tuple(offset * n)), cut


def _leaves(node: TreeNode, path=()):
    if node.piece is not None:
        return [(path, node.piece)]
    out = []
    for side, children in ((0, node.negative), (1, node.positive)):
        for j, c in enumerate(children):
            out += _leaves(c, path + ((side, j),))
    return out


def _tree(root: TreeNode) -> Tree:
    return Tree(root, tuple(_leaves(root)), 0.0, 0.0)


def _box_tree():
    """A unit cube cut into thirds of 0.2, 0.3 and 0.5 (the second cut tilted by 30 deg)."""
    cube = Piece.of(manifold3d.Manifold.cube((1.0, 1.0, 1.0)))
    p1, c1 = _split(cube, UP, 0.2)
    top = c1.positive[0]
    # the tilted plane through the cube's centre: 0.3 m^3 of the top slab below it, 0.5 above
    p2, c2 = _split(top, TILTED, float(TILTED @ np.array([0.5, 0.5, 0.5])))
    root = TreeNode(p1, (TreeNode(piece=c1.negative[0]),),
                    (TreeNode(p2, (TreeNode(piece=c2.negative[0]),), (TreeNode(piece=c2.positive[0]),)),))
    return cube, _tree(root)


def test_three_unequal_slabs_become_equal_with_the_same_normals():
    cube, tree = _box_tree()
    assert coefficient_of_variation(tree.volumes) > 0.2
    out = balance_tree(tree, cube, 1e-9, 8)
    assert out is not None
    vols = np.array([p.volume for _, p in out.leaves])
    assert vols == pytest.approx([1 / 3] * 3, rel=1e-7)
    assert out.root.plane.normal == tree.root.plane.normal
    assert out.root.positive[0].plane.normal == tree.root.positive[0].plane.normal
    assert out.root.plane.offset == pytest.approx(1 / 3, rel=1e-7)
    assert [path for path, _ in out.leaves] == [path for path, _ in tree.leaves]
    assert all(len(p.solid.decompose()) == 1 for _, p in out.leaves)
    assert out.cuts_made <= 2 * 8


def test_a_cut_keeps_as_many_pieces_on_each_side():
    """A U whose top cut leaves its two uprights: equal thirds would need the cut below the base's top,
    where the uprights join, so the cut stays just above it and the uprights stay two chunks."""
    u = (manifold3d.Manifold.cube((1.0, 0.2, 0.2)) + manifold3d.Manifold.cube((0.2, 0.2, 0.45)).translate((0, 0, 0.2))
         + manifold3d.Manifold.cube((0.2, 0.2, 0.45)).translate((0.8, 0, 0.2)))
    piece = Piece.of(u)
    plane, cut = _split(piece, UP, 0.5)
    assert len(cut.positive) == 2
    tree = _tree(TreeNode(plane, tuple(TreeNode(piece=p) for p in cut.negative),
                          tuple(TreeNode(piece=p) for p in cut.positive)))
    out = balance_tree(tree, piece, 1e-9, 8)
    assert out is not None
    assert len(out.root.negative) == 1 and len(out.root.positive) == 2
    assert 0.2 < out.root.plane.offset < 0.5  # moved down towards the base, never through it
    vols = np.array([p.volume for _, p in out.leaves])
    assert vols.sum() == pytest.approx(u.volume(), rel=1e-9)
    assert coefficient_of_variation(vols) < coefficient_of_variation(tree.volumes)
    assert all(len(p.solid.decompose()) == 1 for _, p in out.leaves)


def test_balancing_is_deterministic_and_refuses_zero_tries():
    cube, tree = _box_tree()
    a, b = balance_tree(tree, cube, 1e-9, 8), balance_tree(tree, cube, 1e-9, 8)
    assert [p.volume for _, p in a.leaves] == [p.volume for _, p in b.leaves]
    with pytest.raises(ValueError, match="iterations=0"):
        balance_tree(tree, cube, 1e-9, 0)


def test_plans_already_equal_are_left_alone():
    """Balancing runs only above search.count_cv_goal: the box's plan is the same with it off."""
    box = builtin_mesh("box")
    fleet = FleetConfig.uniform(4, 7.0)
    on = chunk_mesh(box, Config(fleet=fleet))
    off = chunk_mesh(box, Config(fleet=fleet, search=SearchConfig(balance_iterations=0)))
    assert on.volumes_m3.tolist() == off.volumes_m3.tolist()
    assert [c.bounds for c in on.chunks] == [c.bounds for c in off.chunks]


def test_the_pass_is_skipped_with_the_overhang_term_on():
    """The pass evens volumes only: with search.weight_overhang on, the ring in 9 x 8 L tanks keeps the
    search's trade-off (CV 0.012), which the pass would even out with the term off (see
    tests/geometry/test_chunker_properties.py)."""
    mesh = procedural_mesh("ring", 64e-3, 0.5, 0.8)
    plan = chunk_mesh(mesh, Config(fleet=FleetConfig.uniform(9, 8.0), search=SearchConfig(weight_overhang=0.5)))
    assert len(plan.chunks) == 9 and plan.cv > 0.01
