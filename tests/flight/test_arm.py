"""The actuated arm follows the tool axis: per-move yaw and joint angle, smooth transitions, the
compensated body reference, the joint's range."""

import math

import numpy as np
import pytest

from aerial_print_env.config import ArmConfig, FleetConfig, FlightConfig
from aerial_print_env.flight.arm import axis_angle_deg, move_targets, servo_command
from aerial_print_env.flight.kinematics import (body_position, body_reference_following, flat_attitude,
                                                forward)
from aerial_print_env.flight.shapes import square
from aerial_print_env.flight.trajectory import body_reference_from, nozzle_reference
from aerial_print_env.slicing.toolpath import MoveType, Toolpath

ARM = ArmConfig(mode="actuated")
FLEET = FleetConfig(count=1, arm=ARM)
FLIGHT = FlightConfig()


def unit(v: tuple[float, float, float]) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def two_layers(axis0: np.ndarray, axis1: np.ndarray) -> Toolpath:
    """Two square layers, each with its own tool axis, joined by a travel move."""
    a, b = square(0.16, 0.05, (0.4, 0.0)), square(0.16, 0.056, (0.4, 0.0))
    travel = (a.end[-1:], b.start[:1])
    cat = np.concatenate
    return Toolpath(cat([a.start, travel[0], b.start]), cat([a.end, travel[1], b.end]),
                    cat([a.volume, [0.0], b.volume]), cat([a.feed, [0.0], b.feed]),
                    cat([np.zeros(len(a), int), [1], np.ones(len(b), int)]),
                    cat([a.kind, [int(MoveType.TRAVEL)], b.kind]).astype(np.int8),
                    cat([np.tile(axis0, (len(a), 1)), [axis1], np.tile(axis1, (len(b), 1))]))


@pytest.fixture(scope="module")
def refs():
    tp = two_layers(unit((-1.0, 0.0, 1.0)), unit((0.0, 1.0, 1.2)))
    nozzle = nozzle_reference(tp, FLEET, FLIGHT, pad=(0.4, 0.0, 0.0), speed=0.1, chunk=3)
    return tp, nozzle, body_reference_from(nozzle, FLEET, FLIGHT)


def test_the_reference_reproduces_the_gcode_tool_axis_while_extruding(refs):
    tp, nozzle, body = refs
    rot = flat_attitude(body.acceleration, body.yaw)
    _, axis = forward(body.position, rot, body.arm_angle, ARM.length_to_joint, ARM.length_to_nozzle)
    ext = nozzle.extruding
    err = axis_angle_deg(axis[ext], tp.tool_axis[nozzle.segment[ext]])
    assert err.max() < 0.5
    # and the nominal (level-body) plan is the G-code's axis itself
    assert axis_angle_deg(nozzle.tool_axis[ext], tp.tool_axis[nozzle.segment[ext]]).max() < 1e-6


def test_yaw_and_joint_angle_are_continuous_in_value_and_rate_within_limits(refs):
    _, nozzle, body = refs
    dt = nozzle.dt
    limits = ((FLIGHT.max_yaw_rate, FLIGHT.max_yaw_acceleration), (ARM.max_rate, ARM.max_acceleration))
    for ref, lean in ((nozzle, 0.0), (body, 1.0)):  # the body's: plus what its lean asks (at corners)
        for (value, rate, acc), (limit, acc_limit) in zip(
                ((ref.yaw, ref.yaw_rate, ref.yaw_acceleration), (ref.arm_angle, ref.arm_rate, ref.arm_acceleration)),
                limits):
            assert np.abs(rate).max() <= limit * (1 + 1e-6) + 0.1 * lean
            assert np.abs(acc).max() <= acc_limit * (1 + 1e-6) + 3.0 * lean
            assert np.abs(np.diff(value)).max() <= (limit * (1 + 1e-6) + 0.1 * lean) * dt  # no jumps in value
            assert np.abs(np.diff(rate)).max() <= (acc_limit * (1 + 1e-6) + 3.0 * lean) * dt  # nor in rate
            np.testing.assert_allclose(np.gradient(value, dt), rate, atol=1e-3)  # rate is the value's
    assert nozzle.arm_angle[0] == ARM.tilt and nozzle.arm_angle[-1] == ARM.tilt  # the rest pose at both ends
    assert abs(math.remainder(nozzle.yaw[-1] - FLIGHT.yaw, 2 * math.pi)) < 1e-12
    assert np.all(np.abs(body.arm_angle) <= ARM.joint_range)


def test_the_layer_change_turns_during_the_travel_move(refs):
    tp, nozzle, _ = refs
    moving = (np.abs(nozzle.arm_rate) > 1e-9) | (np.abs(nozzle.yaw_rate) > 1e-9)
    assert not np.any(moving & nozzle.extruding)


def test_yaw_takes_the_shorter_way_round():
    axis = np.array([unit((math.cos(math.radians(170)), math.sin(math.radians(170)), 1.0))])
    yaw, theta = move_targets(axis, 0.0, 0.0, ARM, FLIGHT)
    assert abs(yaw[0] - math.radians(-10)) < 1e-9 and theta[0] < 0  # not +170 deg with theta > 0
    yaw, theta = move_targets(axis, math.radians(160), 0.0, ARM, FLIGHT)
    assert abs(yaw[0] - math.radians(170)) < 1e-9 and theta[0] > 0
    yaw, theta = move_targets(axis, 2 * math.pi, 0.0, ARM, FLIGHT)  # unwrapped: stays near 2 pi
    assert abs(yaw[0] - (2 * math.pi - math.radians(10))) < 1e-9


def test_a_tool_axis_beyond_the_joint_range_is_refused_naming_chunk_and_move():
    tp = two_layers(unit((0.0, 0.0, 1.0)), unit((1.0, 0.0, 0.1)))
    with pytest.raises(ValueError, match=r"chunk 7: toolpath move 4 .*84\.3 deg .*joint_range"):
        nozzle_reference(tp, FLEET, FLIGHT, speed=0.1, chunk=7)


def test_forward_and_inverse_agree_with_a_moving_joint(refs):
    rng = np.random.default_rng(3)
    k = 200
    theta = 0.6 * np.sin(np.linspace(0, 6, k))
    rot = flat_attitude(rng.normal(scale=0.5, size=(k, 3)), rng.uniform(-3, 3, k))
    p_n = rng.normal(size=(k, 3))
    p_b = body_position(p_n, rot, theta, ARM.length_to_joint, ARM.length_to_nozzle)
    back, _ = forward(p_b, rot, theta, ARM.length_to_joint, ARM.length_to_nozzle)
    np.testing.assert_allclose(back, p_n, atol=1e-12)
    # and the inversion of a whole reference: its body, attitude and joint put the nozzle back
    _, nozzle, body = refs
    p_b, acc, rot, yaw, theta = body_reference_following(
        nozzle.position, nozzle.tool_axis, nozzle.yaw, nozzle.arm_angle, nozzle.dt, ARM.length_to_joint,
        ARM.length_to_nozzle, iterations=12)
    p, axis = forward(p_b, rot, theta, ARM.length_to_joint, ARM.length_to_nozzle)
    assert np.abs(p - nozzle.position).max() < 2e-5
    assert axis_angle_deg(axis, nozzle.tool_axis)[nozzle.extruding].max() < 0.05
    np.testing.assert_allclose(rot, flat_attitude(acc, yaw), atol=1e-12)
    np.testing.assert_allclose(yaw, body.yaw, atol=1e-4)


def test_rigid_and_passive_references_do_not_follow():
    tp = two_layers(unit((-1.0, 0.0, 1.0)), unit((-1.0, 0.0, 1.0)))
    for mode in ("rigid", "passive"):
        fleet = FleetConfig(count=1, arm=ArmConfig(mode=mode))
        ref = nozzle_reference(tp, fleet, FLIGHT, speed=0.1)
        assert not ref.follows_axis and np.all(ref.yaw == FLIGHT.yaw)


def test_servo_command_adds_the_load_and_inertia_feed_forward():
    cmd = servo_command(np.array([0.0, 0.5]), np.zeros(2), np.zeros(2), np.full(2, 9.81), ARM)
    assert cmd[0] == 0.0
    expected = 0.5 + ARM.mass * ARM.length_to_nozzle * 9.81 * math.sin(0.5) / ARM.servo_kp
    assert abs(cmd[1] - expected) < 1e-12
