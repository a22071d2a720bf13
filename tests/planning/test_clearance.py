"""The rotor clearance: a chunk whose material rises into the rotors of the UAV printing a
neighbour blocks it when printed first; pairs that block each other; the arm that would clear them."""

from __future__ import annotations

import numpy as np
import pytest

from aerial_print_env.config import load_config
from aerial_print_env.planning.clearance import rotor_clearance


def block(x0: float, x1: float, z1: float, y: float = 0.0, step: float = 0.01) -> np.ndarray:
    """Extruding points filling a thin wall from x0 to x1, z from 0 to z1 (m)."""
    xs, zs = np.arange(x0, x1 + 1e-9, step), np.arange(0.0, z1 + 1e-9, step)
    xx, zz = np.meshgrid(xs, zs)
    return np.c_[xx.ravel(), np.full(xx.size, y), zz.ravel()]


@pytest.fixture()
def fleet():
    return load_config().fleet


def test_a_tall_neighbour_blocks_a_low_chunk_printed_after_it(fleet) -> None:
    u, arm = fleet.uav, fleet.arm
    c = arm.length_to_joint + arm.length_to_nozzle - u.rotor_radius
    reach = u.rotor_arm + u.rotor_radius
    low, tall = block(0.0, 0.3, 0.05), block(0.32, 0.6, c + 0.2)
    clr = rotor_clearance({0: low, 1: tall}, fleet)
    assert clr.clear_m == pytest.approx(c) and clr.reach_m == pytest.approx(reach)
    assert set(clr.blocking) == {(0, 1)}  # the low chunk cannot be printed after the tall one
    assert clr.blocking[(0, 1)] == pytest.approx(c + 0.2, abs=0.011)
    assert clr.mutual == () and clr.arm_needed_m(u.rotor_radius) == 0.0
    assert clr.violated({0: 10.0, 1: 0.0}) == [(0, 1)] and clr.violated({0: 0.0, 1: 10.0}) == []
    far = rotor_clearance({0: low, 1: block(0.3 + reach + 0.05, 1.5, c + 0.2)}, fleet)
    assert far.blocking == {}  # out of the rotors' reach


def test_two_tall_neighbours_block_each_other(fleet) -> None:
    u, arm = fleet.uav, fleet.arm
    c = arm.length_to_joint + arm.length_to_nozzle - u.rotor_radius
    a, b = block(0.0, 0.3, c + 0.1), block(0.32, 0.6, c + 0.15)
    clr = rotor_clearance({0: a, 1: b}, fleet)
    assert clr.mutual == ((0, 1),)
    need = clr.arm_needed_m(u.rotor_radius)  # the smaller lead (A's top over B's base) + the rotor radius
    assert need == pytest.approx(c + 0.1 + u.rotor_radius, abs=0.011)
    line = clr.summary({0: 0.0, 1: 5.0}, u.rotor_radius)
    assert "2 chunk pairs" in line and "blocker first in 1" in line and "1 pairs block each other" in line
    assert f"an arm of {need:.2f} m" in line
    # with that arm, neither blocks the other both ways any more
    longer = load_config(None, {"fleet": {"arm": {"length_to_nozzle": arm.length_to_nozzle + need
                                                  - (arm.length_to_joint + arm.length_to_nozzle) + 0.02}}}).fleet
    assert rotor_clearance({0: a, 1: b}, longer).mutual == ()


class _Path:
    """What the clearance reads of a toolpath: the moves' ends and which extrude."""

    def __init__(self, points: np.ndarray) -> None:
        self.end, self.extruding = points, np.ones(len(points), bool)


def test_ordering_prints_the_blocked_chunk_first(fleet) -> None:
    import networkx as nx

    from aerial_print_env.planning.build import clearance_order

    c = fleet.arm.length_to_joint + fleet.arm.length_to_nozzle - fleet.uav.rotor_radius
    paths = {0: _Path(block(0.32, 0.6, c + 0.2)), 1: _Path(block(0.0, 0.3, 0.05)), 2: _Path(block(3.0, 3.3, 0.05))}
    graph = nx.DiGraph()
    graph.add_nodes_from([0, 1, 2], ground=True)
    order = clearance_order(graph, [0, 1, 2], paths, fleet)
    assert order == [1, 0, 2]  # the low chunk before its tall neighbour; the far one keeps its place
    assert graph.edges[1, 0]["kind"] == "clearance"


def test_ordering_refuses_chunks_that_block_each_other(fleet) -> None:
    import networkx as nx

    from aerial_print_env.planning.build import clearance_order
    from aerial_print_env.planning.errors import PlanningError

    c = fleet.arm.length_to_joint + fleet.arm.length_to_nozzle - fleet.uav.rotor_radius
    paths = {0: _Path(block(0.0, 0.3, c + 0.1)), 1: _Path(block(0.32, 0.6, c + 0.15))}
    graph = nx.DiGraph()
    graph.add_nodes_from([0, 1], ground=True)
    with pytest.raises(PlanningError, match=r"1 chunk pairs block each other.*chunks 0 and 1.*an arm of 0\.\d\d m"):
        clearance_order(graph, [0, 1], paths, fleet)
