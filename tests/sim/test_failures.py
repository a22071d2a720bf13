"""Failure detection: ground, other UAVs, the part, flips, leaving the site, NaN."""

from __future__ import annotations

import numpy as np

from aerial_print_env.config import FleetConfig
from aerial_print_env.config.scenario import FailureConfig
from aerial_print_env.sim.disturbances import small_rotations
from aerial_print_env.sim.failures import Failure, PartGrid, UAVShape, detect_failures

FLEET = FleetConfig(count=3)
SHAPE = UAVShape(FLEET)
HANG = FLEET.arm.length_to_joint + FLEET.arm.length_to_nozzle


def fleet_at(pos: np.ndarray, rot: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    pos = np.asarray(pos, float)
    rot = np.tile(np.eye(3), (len(pos), 1, 1)) if rot is None else rot
    nozzle = pos + np.einsum("nij,j->ni", rot, [0.0, 0.0, -HANG])
    return pos, rot, nozzle


def codes(pos, rot=None, grid=None, active=None, ref=None) -> list[Failure]:
    p, r, z = fleet_at(pos, rot)
    active = np.ones(len(p), bool) if active is None else active
    return [Failure(c) for c in detect_failures(SHAPE, FailureConfig(), p, r, z, active, grid, ref)]


def test_hovering_apart_is_fine() -> None:
    assert codes([[0, 0, 1.0], [2, 0, 1.0], [0, 2, 1.5]]) == [Failure.NONE] * 3


def test_ground_hit_and_fall() -> None:
    low = [[0, 0, HANG - 0.05], [2, 0, 1.0]]
    assert codes(low) == [Failure.HIT_GROUND, Failure.NONE]
    # nozzle resting on the ground while its reference is well above: it fell
    resting = [[0, 0, HANG + 0.002]]
    ref = np.array([[0, 0, 0.2]])
    assert codes(resting, ref=ref) == [Failure.HIT_GROUND]
    assert codes(resting, ref=np.array([[0, 0, 0.006]])) == [Failure.NONE]  # printing a first layer


def test_uav_collision_names_both() -> None:
    assert codes([[0, 0, 1.0], [0.5, 0, 1.0], [3, 0, 1.0]]) == [Failure.HIT_UAV, Failure.HIT_UAV, Failure.NONE]
    # one above the other, farther apart than the arm reaches: fine
    assert codes([[0, 0, 1.0], [0, 0, 1.0 + HANG + 0.4]])[:2] == [Failure.NONE, Failure.NONE]


def test_inactive_uavs_are_ignored() -> None:
    got = codes([[0, 0, 1.0], [0.3, 0, 1.0]], active=np.array([True, False]))
    assert got == [Failure.NONE, Failure.NONE]


def test_flip_and_site() -> None:
    rot = small_rotations(np.array([[np.radians(100), 0, 0], [0, 0, 0]]))
    assert codes([[0, 0, 2.0], [0, 3, 2.0]], rot)[0] == Failure.FLIP
    assert codes([[9.0, 0, 2.0]]) == [Failure.LEFT_SITE]
    assert codes([[0, 0, 9.0]]) == [Failure.LEFT_SITE]


def test_nan_state() -> None:
    assert codes([[np.nan, 0, 1.0], [2, 0, 1.0]]) == [Failure.NAN_STATE, Failure.NONE]


def test_hitting_the_part_but_not_printing_on_it() -> None:
    grid = PartGrid(np.array([-0.2, -0.2, 0.0]), np.array([0.2, 0.2, 0.3]), 0.01)
    xs = np.linspace(-0.1, 0.1, 21)
    block = np.array([[x, y, z] for x in xs for y in xs for z in np.linspace(0.0, 0.2, 21)])
    grid.add(block)
    # nozzle printing on the top of the block: fine
    top = [[0.0, 0.0, 0.205 + HANG]]
    assert codes(top, grid=grid) == [Failure.NONE]
    # body sunk so the arm passes through the block: a hit
    sunk = [[0.0, 0.0, 0.05 + HANG]]
    assert codes(sunk, grid=grid) == [Failure.HIT_PART]
