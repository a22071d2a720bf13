"""Failure detection: ground, other UAVs, the part, flips, leaving the site, NaN."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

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


# -- the compiled checks against the numpy implementation they replaced ----------------------------

_PROBES = np.array([[0, 0, 0], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


def spheres(shape, pos: np.ndarray, rot: np.ndarray, nozzle: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World centres (N, S, 3), radii (S,) and an arm mask (S,) of a UAVShape's spheres for N UAVs."""
    fixed = pos[:, None, :] + np.einsum("nij,sj->nsi", rot, shape.fixed)
    arm = pos[:, None, :] + shape.arm_fraction[None, :, None] * (nozzle - pos)[:, None, :]
    centres = np.concatenate([fixed, arm], axis=1)
    radii = np.concatenate([shape.fixed_radius, np.full(len(shape.arm_fraction), shape.arm_radius)])
    is_arm = np.r_[np.zeros(len(shape.fixed), bool), np.ones(len(shape.arm_fraction), bool)]
    return centres, radii, is_arm


def occupied(grid, points: np.ndarray) -> np.ndarray:
    """Whether each point (..., 3) lies in an occupied voxel of a PartGrid."""
    idx = np.floor((np.asarray(points, float) - grid.lo) / grid.voxel).astype(np.int64)
    inside = np.all((idx >= 0) & (idx < np.array(grid.occ.shape)), axis=-1)
    idx = np.where(inside[..., None], idx, 0)
    return inside & grid.occ[idx[..., 0], idx[..., 1], idx[..., 2]]


def _reference_codes(
    shape: UAVShape,
    cfg: FailureConfig,
    pos: np.ndarray,
    rot: np.ndarray,
    nozzle: np.ndarray,
    active: np.ndarray,
    grid: PartGrid | None = None,
    nozzle_ref: np.ndarray | None = None,
    ground_penetration: float = 0.01,
    ground_drop: float = 0.02,
) -> np.ndarray:
    """The numpy implementation the compiled kernel replaced, kept here as the reference."""
    n = len(pos)
    code = np.zeros(n, dtype=np.int64)
    finite = np.isfinite(pos).all(axis=1) & np.isfinite(rot).all(axis=(1, 2)) & np.isfinite(nozzle).all(axis=1)
    code[active & ~finite] = Failure.NAN_STATE
    ok = np.flatnonzero(active & finite)
    if len(ok) == 0:
        return code
    p, r, z = pos[ok], rot[ok], nozzle[ok]
    centres, radii, _ = spheres(shape, p, r, z)
    found = np.zeros(len(ok), dtype=np.int64)

    def flag(mask: np.ndarray, reason: Failure) -> None:
        found[mask & (found == 0)] = reason

    flag((p[:, 0] ** 2 + p[:, 1] ** 2 > cfg.site_radius ** 2) | (p[:, 2] > cfg.ceiling), Failure.LEFT_SITE)
    flag(r[:, 2, 2] < math.cos(math.radians(cfg.max_tilt_deg)), Failure.FLIP)
    # the ground: no sphere but the nozzle's may reach below z = 0; the nozzle tip may touch, not sink in
    low = (centres[:, :-1, 2] - radii[None, :-1]).min(axis=1)
    down = (low < -ground_penetration) | (z[:, 2] < -ground_penetration)
    if nozzle_ref is not None:
        zr = nozzle_ref[ok, 2]
        down |= (z[:, 2] < ground_penetration) & (zr - z[:, 2] > ground_drop)
    flag(down, Failure.HIT_GROUND)
    # other UAVs: only pairs whose bodies are close enough for any of their spheres to touch
    if len(ok) > 1:
        reach = 2.0 * (float(np.max(np.linalg.norm(shape.fixed, axis=1) + shape.fixed_radius))
                       + float(np.max(np.linalg.norm(z - p, axis=1))) + shape.arm_radius)
        dp = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
        near = np.argwhere(np.triu(dp < reach, 1))
        if len(near):
            a, b = near[:, 0], near[:, 1]
            d = np.linalg.norm(centres[a][:, :, None, :] - centres[b][:, None, :, :], axis=3)
            touch = (d < radii[None, :, None] + radii[None, None, :]).any(axis=(1, 2))
            hit_uav = np.zeros(len(ok), bool)
            hit_uav[a[touch]] = True
            hit_uav[b[touch]] = True
            flag(hit_uav, Failure.HIT_UAV)
    # the printed part: probe each sphere's centre and six extreme points, away from the nozzle
    if grid is not None and grid.any:
        lo, hi = grid.lo, grid.lo + grid.voxel * np.array(grid.occ.shape)
        span = float(np.max(np.linalg.norm(z - p, axis=1))) + 1.0
        close = np.all((p > lo - span) & (p < hi + span), axis=1)
        if close.any():
            c, zc = centres[close], z[close]
            far = np.linalg.norm(c - zc[:, None, :], axis=2) > shape.exempt_near_nozzle + radii[None, :]
            probes = c[:, :, None, :] + radii[None, :, None, None] * _PROBES[None, None, :, :]
            hit = np.zeros(len(ok), bool)
            hit[close] = (occupied(grid, probes).any(axis=2) & far).any(axis=1)
            flag(hit, Failure.HIT_PART)
    code[ok] = found
    return code


@settings(max_examples=150, deadline=None)
@given(st.integers(1, 5), st.integers(0, 2 ** 32 - 1), st.booleans(), st.booleans())
def test_compiled_checks_equal_the_numpy_reference(n, seed, with_grid, with_ref) -> None:
    rng = np.random.default_rng(seed)
    pos = rng.uniform([-1.0, -1.0, 0.2], [1.0, 1.0, 1.6], (n, 3))
    pos[rng.random(n) < 0.1] *= 6.0  # some leave the site
    rot = small_rotations(rng.normal(0.0, 0.6, (n, 3)))
    theta = rng.uniform(-0.6, 0.6, n)
    arm = np.stack([-FLEET.arm.length_to_nozzle * np.sin(theta), np.zeros(n),
                    -FLEET.arm.length_to_joint - FLEET.arm.length_to_nozzle * np.cos(theta)], 1)
    nozzle = pos + np.einsum("nij,nj->ni", rot, arm)
    active = rng.random(n) < 0.9
    ref = nozzle + rng.normal(0.0, 0.05, (n, 3)) if with_ref else None
    grid = None
    if with_grid:
        grid = PartGrid(np.array([-0.6, -0.6, 0.0]), np.array([0.6, 0.6, 0.8]), 0.01)
        grid.add(rng.uniform([-0.6, -0.6, 0.0], [0.6, 0.6, 0.8], (20000, 3)))
    cfg = FailureConfig()
    got = detect_failures(SHAPE, cfg, pos, rot, nozzle, active, grid, ref)
    want = _reference_codes(SHAPE, cfg, pos, rot, nozzle, active, grid, ref)
    np.testing.assert_array_equal(got, want)


def test_docked_and_wrecked_uavs_are_obstacles_named_in_the_hit() -> None:
    """A flying UAV touching a UAV that is not checked (docked, a wreck) fails with HIT_UAV and names
    it; the obstacle itself gets no code; two obstacles touching each other flag nothing."""
    p, r, z = fleet_at([[0, 0, 1.0], [0.5, 0, 1.0], [3, 0, 1.0], [3.4, 0, 1.0]])
    active = np.array([True, False, False, False])
    hit = np.empty(4, dtype=np.int64)
    got = detect_failures(SHAPE, FailureConfig(), p, r, z, active, obstacle=~active, hit=hit)
    assert [Failure(c) for c in got] == [Failure.HIT_UAV, Failure.NONE, Failure.NONE, Failure.NONE]
    assert list(hit) == [1, -1, -1, -1]
    # without obstacles (the default) the same UAV passes, and a UAV clear of all names nobody
    assert codes([[0, 0, 1.0], [0.5, 0, 1.0]], active=np.array([True, False])) == [Failure.NONE] * 2
    got = detect_failures(SHAPE, FailureConfig(), p[[0, 2]], r[[0, 2]], z[[0, 2]], np.array([True, False]),
                          obstacle=np.array([False, True]), hit=hit[:2])
    assert list(got) == [0, 0] and list(hit[:2]) == [-1, -1]


def test_a_non_finite_obstacle_is_not_hit() -> None:
    p, r, z = fleet_at([[0, 0, 1.0], [0.5, 0, 1.0]])
    p[1] = np.nan
    got = detect_failures(SHAPE, FailureConfig(), p, r, z, np.array([True, False]), obstacle=np.array([False, True]))
    assert list(got) == [0, 0]


def test_wreck_rest_on_ground_and_on_part() -> None:
    from aerial_print_env.sim.failures import wreck_rest

    p, r, z = fleet_at([[0, 0, HANG + 0.05], [2, 0, HANG - 0.01], [0, 2, HANG + 0.3]])
    ground, part = wreck_rest(SHAPE, p, r, z)
    assert list(ground) == [False, True, False] and not part.any()
    grid = PartGrid(np.array([-0.5, 1.5, 0.0]), np.array([0.5, 2.5, 0.5]), 0.02)
    grid.add(np.array([[0.0, 2.0, HANG + 0.3 - SHAPE.fixed_radius[0] - 0.005]]))  # a bead under UAV 2's hub
    ground, part = wreck_rest(SHAPE, p, r, z, grid)
    assert list(ground) == [False, True, False] and list(part) == [False, False, True]


@settings(max_examples=30, deadline=None)
@given(yaw=st.floats(-math.pi, math.pi), tilt=st.floats(0.0, 1.2))
def test_lying_pose_rests_on_the_ground_upside_down(yaw, tilt) -> None:
    from aerial_print_env.flight.kinematics import arm_vector
    from aerial_print_env.sim.failures import _spheres, lying_pose

    rot = small_rotations(np.array([[tilt, 0.0, yaw]]))[0]
    arm = arm_vector(0.0, FLEET.arm.length_to_joint, FLEET.arm.length_to_nozzle)
    q = lying_pose(SHAPE, np.array([1.0, -2.0, 0.7]), rot, arm)
    assert q[:2] == pytest.approx([1.0, -2.0]) and np.linalg.norm(q[3:]) == pytest.approx(1.0)
    w, x, y, zq = q[3:]
    rest = np.array([[1 - 2 * (y * y + zq * zq), 2 * (x * y - w * zq), 2 * (x * zq + w * y)],
                     [2 * (x * y + w * zq), 1 - 2 * (x * x + zq * zq), 2 * (y * zq - w * x)],
                     [2 * (x * zq - w * y), 2 * (y * zq + w * x), 1 - 2 * (x * x + y * y)]])
    assert rest[2, 2] == pytest.approx(-1.0)  # turned over
    nozzle = q[None, :3] + (rest @ arm)[None]
    centre, radius = _spheres(SHAPE, q[None, :3], rest[None], nozzle)
    assert (centre[0, :, 2] - radius).min() == pytest.approx(0.0, abs=1e-12)  # lowest point on the ground
    assert nozzle[0, 2] > q[2]  # the arm points up
    assert q[2] == pytest.approx(FLEET.uav.rotor_radius)  # on its rotor discs


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2 ** 32 - 1))
def test_marking_the_grid_is_the_numpy_indexing(seed: int) -> None:
    """``PartGrid.add`` (one compiled call) marks what the numpy voxel indexing marks; points off
    the grid, NaN or infinite mark nothing."""
    rng = np.random.default_rng(seed)
    grid = PartGrid(np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 1.0]), 0.05)
    ref = grid.occ.copy()
    p = rng.uniform(-1.4, 1.4, (60, 3))
    p[rng.random(60) < 0.1, int(rng.integers(3))] = np.nan
    p[rng.random(60) < 0.05, int(rng.integers(3))] = -np.inf
    with np.errstate(invalid="ignore"):
        idx = np.floor((p - grid.lo) / grid.voxel)
    inside = np.all(np.isfinite(idx) & (idx >= 0) & (idx < np.array(grid.occ.shape)), axis=1)
    i = idx[inside].astype(np.int64)
    ref[i[:, 0], i[:, 1], i[:, 2]] = True
    grid.add(p)
    np.testing.assert_array_equal(grid.occ, ref)
    assert grid.any == bool(inside.any())
