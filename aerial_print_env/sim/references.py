"""Reference tracks on the controller's grid: a chunk's print, a transit leg, all in one pool.

Every UAV follows one *track* at a time: a run of rows in a :class:`TrackPool`, one row per
controller tick, holding the body's flat-output reference with its attitude feed-forward, the
nozzle's reference position, the extrusion flow and the toolpath segment. Looking up the
reference of the whole fleet is then one gather, whatever each UAV is doing.

A chunk's print track comes from the flight stack (``nozzle_reference`` then
``body_reference_from``): it starts at rest above the chunk's first point, at approach height,
goes down, prints, and climbs back to rest at approach height. With an actuated arm (the
scenario's effective arm mode) the track's yaw and joint angle follow the chunk's tool axis,
turning from and back to the rest pose (``flight.yaw``, ``arm.tilt``) while it hovers at both ends.
Its flow is scaled so that the material of the track equals the toolpath's exactly. Transit legs
are septic rest-to-rest moves (:mod:`aerial_print_env.sim.legs`) with the nozzle hanging straight
below the body (the arm at its tilt).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import Config
from ..flight.controller import flat_feedforward
from ..flight.kinematics import arm_vector
from ..flight.state import FlatReference
from ..slicing.toolpath import Toolpath
from .legs import evaluate_legs, leg_duration

#: the named layout of a pool row (one row per controller tick); kernels, envs and tests import it
COLUMNS = ("position", "velocity", "acceleration", "jerk", "snap", "omega_d", "domega_d", "nozzle")
BODY, BODY_VEL, BODY_ACC, BODY_JERK, BODY_SNAP = slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12), slice(12, 15)
OMEGA_D, DOMEGA_D, NOZZLE = slice(15, 18), slice(18, 21), slice(21, 24)
REF_YAW, REF_YAW_RATE, REF_YAW_ACC = 24, 25, 26
FLOW = 27  #: material flow of the reference, m^3/s
EXTRUDING = 28  #: 1 while the reference extrudes
SEGMENT = 29  #: index of the toolpath move the reference is on (-1: approach, departure, transit)
PATH_S = 30  #: where the reference is along the chunk's extrusion path (arc length over extruding moves), m
ARM_ANGLE = 31  #: the arm joint's reference angle, rad (the tilt unless an actuated arm follows the tool axis)
ARM_SERVO = 32  #: the actuated arm servo's command, the joint angle with its feed-forward (flight.arm.servo_command)
TOOL_AXIS = slice(33, 36)  #: the planned tool axis (unit, world; +z rotated by the tilt at the yaw when not following)
WIDTH = 36
DTYPE = np.float32
_WIDTH, _YAW, _FLOW, _EXT, _SEG = WIDTH, REF_YAW, FLOW, EXTRUDING, SEGMENT


def extrusion_arc(toolpath: Toolpath) -> np.ndarray:
    """Arc length of the extrusion path before each move (N,): the sum of the lengths of the
    extruding moves before it, m. The extrusion path is the chunk's extruding moves end to end."""
    ext_len = np.where(toolpath.extruding, toolpath.length, 0.0)
    return np.concatenate([[0.0], np.cumsum(ext_len)[:-1]]) if len(toolpath) else np.zeros(0)


def path_position(toolpath: Toolpath, nozzle: np.ndarray, segment: np.ndarray) -> np.ndarray:
    """Extrusion-path arc length (K,) of reference nozzle points (K, 3) on toolpath moves ``segment``
    (K,): the move's start plus the point's projection onto it (clamped); a travel move, or -1
    before the first move, gives the arc where extrusion next starts (the end for rows past it)."""
    seg = np.asarray(segment, dtype=np.int64)
    before = extrusion_arc(toolpath)
    out = np.zeros(len(seg))
    if len(toolpath) == 0:
        return out
    valid = seg >= 0
    s = np.clip(seg, 0, len(toolpath) - 1)
    a, b = toolpath.start[s], toolpath.end[s]
    ab = b - a
    length = np.linalg.norm(ab, axis=1)
    t = np.einsum("ij,ij->i", np.asarray(nozzle, float) - a, ab) / np.where(length > 0, length, 1.0)
    along = np.where(toolpath.extruding[s], np.clip(t, 0.0, length), 0.0)
    out = before[s] + along
    total = float(np.where(toolpath.extruding, toolpath.length, 0.0).sum())
    if (~valid).any():  # -1 rows: before the first move (approach) or after the last (departure)
        first_valid = np.flatnonzero(valid)
        k0 = int(first_valid[0]) if len(first_valid) else len(seg)
        idx = np.arange(len(seg))
        out[~valid] = np.where(idx[~valid] < k0, 0.0, total)
    return out


@dataclass(frozen=True, eq=False)
class Track:
    """Rows of one reference on the controller grid (``rows`` (K, width), stored as float32: the
    position resolution is 0.1 um over a 10 m site, and a whole dome's tracks halve to ~90 MB)."""

    rows: np.ndarray

    def __len__(self) -> int:
        return len(self.rows)

    @property
    def start_body(self) -> np.ndarray:
        return self.rows[0, BODY].copy()

    @property
    def end_body(self) -> np.ndarray:
        return self.rows[-1, BODY].copy()

    @property
    def volume(self) -> float:
        """Material the track extrudes per second of flow summed over rows (times dt gives m^3)."""
        return float(self.rows[:, _FLOW].sum())


def _rows(n: int) -> np.ndarray:
    return np.zeros((n, _WIDTH))


def _fixed_axis(tilt: float, yaw: np.ndarray) -> np.ndarray:
    """Tool axis (K, 3) of an arm held at ``tilt`` below a level body at ``yaw`` (K,)."""
    from ..flight.arm import level_axis

    return level_axis(yaw, np.full(len(yaw), tilt))


def _track_setup(toolpath: Toolpath, config: Config) -> tuple:
    """The fleet settings a chunk's track is built with (the scenario's arm mode) and its "pad": right
    below the toolpath's start at approach height, where the track starts and ends at rest."""
    from dataclasses import replace

    from ..flight.trajectory import TAKEOFF_CLEARANCE

    if not toolpath.extruding.any():
        raise ValueError("a chunk's toolpath must extrude; this one only travels")
    fleet = config.fleet
    mode = config.scenario.effective_arm_mode(fleet.arm.mode)
    if mode != fleet.arm.mode:
        fleet = replace(fleet, arm=replace(fleet.arm, mode=mode))
    first = toolpath.start[0]
    pad = (float(first[0]), float(first[1]), _safe_z(toolpath, config) - TAKEOFF_CLEARANCE)
    return fleet, pad


def _safe_z(toolpath: Toolpath, config: Config) -> float:
    return max(float(toolpath.start[:, 2].max()), float(toolpath.end[:, 2].max())) + config.flight.approach_height


def _controller_grid(duration: float, dt: float) -> np.ndarray:
    t = np.arange(0.0, duration + 0.5 * dt, dt)
    return t[t <= duration + 1e-9]


def print_track_rows(toolpath: Toolpath, config: Config, dt: float, chunk: int | None = None) -> int:
    """How many rows :func:`print_track` gives for the same arguments, from the reference's timing
    alone (milliseconds: no track is built)."""
    from ..flight.trajectory import nozzle_reference_duration

    fleet, pad = _track_setup(toolpath, config)
    duration = nozzle_reference_duration(toolpath, fleet, config.flight, pad=pad,
                                         travel_speed=config.slicer.travel_speed, chunk=chunk)
    return len(_controller_grid(duration, dt))


def print_track_top(toolpath: Toolpath, config: Config) -> float:
    """An upper bound on the highest body point of the chunk's print track (m, float32 as stored),
    from its toolpath alone: the approach height over the toolpath plus the arm's whole length, the
    most the body can be above the nozzle. The track's highest point is at rest at approach height,
    so this is its exact value for an arm hanging straight down (tilt 0, the default)."""
    arm = config.fleet.arm
    return float(np.float32(_safe_z(toolpath, config) + arm.length_to_joint + arm.length_to_nozzle))


def print_track(toolpath: Toolpath, config: Config, dt: float, chunk: int | None = None) -> Track:
    """The print of one chunk as a track on the controller grid of step ``dt`` (``chunk`` names
    it in errors)."""
    from ..flight.arm import servo_command
    from ..flight.params import GRAVITY
    from ..flight.trajectory import body_reference_from, nozzle_reference

    fleet, pad = _track_setup(toolpath, config)
    flight = config.flight
    nozzle = nozzle_reference(toolpath, fleet, flight, pad=pad, speed=None,
                              travel_speed=config.slicer.travel_speed, chunk=chunk)
    body = body_reference_from(nozzle, fleet, flight)
    t = _controller_grid(body.duration, dt)
    b = body.sample(t)
    nz = nozzle.sample(t)
    rows = _rows(len(t))
    for j, name in enumerate(COLUMNS[:-1]):
        rows[:, 3 * j: 3 * j + 3] = getattr(b, name)
    rows[:, NOZZLE] = nz.position
    rows[:, _YAW], rows[:, _YAW + 1], rows[:, _YAW + 2] = b.yaw, b.yaw_rate, b.yaw_acceleration
    flow = np.where(nz.extruding, nz.flow, 0.0)
    total = flow.sum() * dt
    if total <= 0:
        raise ValueError("the chunk's reference extrudes nothing on the controller grid")
    rows[:, _FLOW] = flow * (toolpath.total_volume / total)
    rows[:, _EXT] = nz.extruding
    rows[:, _SEG] = nz.segment
    rows[:, PATH_S] = path_position(toolpath, nz.position, nz.segment)
    if b.follows_axis:
        rows[:, ARM_ANGLE] = b.arm_angle
        g_spec = np.linalg.norm(b.acceleration + np.array([0.0, 0.0, GRAVITY]), axis=1)
        rows[:, ARM_SERVO] = servo_command(b.arm_angle, b.arm_rate, b.arm_acceleration, g_spec, fleet.arm)
        rows[:, TOOL_AXIS] = nz.tool_axis
    else:
        rows[:, ARM_ANGLE] = rows[:, ARM_SERVO] = fleet.arm.tilt
        rows[:, TOOL_AXIS] = _fixed_axis(fleet.arm.tilt, b.yaw)
    return Track(rows.astype(DTYPE))


def leg_track(a: np.ndarray, b: np.ndarray, config: Config, dt: float, yaw: float = 0.0,
              hold: float = 0.0) -> Track:
    """A rest-to-rest straight flight of the body from ``a`` to ``b``, then ``hold`` s at ``b``."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    fl = config.flight
    dur = float(leg_duration(np.linalg.norm(b - a), fl.max_velocity, fl.max_acceleration))
    t = np.arange(0.0, dur + hold + 0.5 * dt, dt)
    k = len(t)
    pos, vel, acc, jerk, snap = evaluate_legs(np.tile(a, (k, 1)), np.tile(b, (k, 1)), np.zeros(k),
                                              np.full(k, dur), t)
    rows = _rows(k)
    rows[:, BODY], rows[:, BODY_VEL], rows[:, BODY_ACC] = pos, vel, acc
    rows[:, BODY_JERK], rows[:, BODY_SNAP] = jerk, snap
    rows[:, _YAW] = yaw
    ref = FlatReference(pos, vel, acc, jerk, snap, rows[:, _YAW], np.zeros(k), np.zeros(k))
    rows[:, OMEGA_D], rows[:, DOMEGA_D] = flat_feedforward(ref)
    arm = config.fleet.arm
    r = arm_vector(arm.tilt, arm.length_to_joint, arm.length_to_nozzle)
    rz = np.array([[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
    rows[:, NOZZLE] = pos + rz @ r
    rows[:, _SEG] = -1
    rows[:, PATH_S] = -1.0  # a transit leg lies on no extrusion path
    rows[:, ARM_ANGLE] = rows[:, ARM_SERVO] = arm.tilt
    rows[:, TOOL_AXIS] = _fixed_axis(arm.tilt, rows[:, _YAW])
    return Track(rows.astype(DTYPE))


class TrackPool:
    """The tracks in flight in one float32 array (rows, width), addressed by first row and length.

    A track is added when a UAV starts to follow it and released when it is done; released row
    ranges are kept on a free list (coalesced, first fit) and reused, so the array holds the
    tracks in flight, not every track of the episode: its size is bounded by the largest set of
    tracks held at once, whatever the print's length. ``fixed`` tracks are added first and never
    released (the batched world's print tracks)."""

    GROW = 65536  #: rows added at least when the array grows

    def __init__(self, fixed: list[Track] | None = None) -> None:
        fixed = list(fixed or [])
        self.data = np.zeros((int(sum(len(t) for t in fixed)) + self.GROW, _WIDTH), dtype=DTYPE)
        self._free: list[list[int]] = [[0, len(self.data)]]  # [first row, rows], sorted, coalesced
        self._held: dict[int, int] = {}  # first row -> rows of every track held
        self._fixed: set[int] = set()
        self.used = 0  #: rows held by tracks now
        self.peak = 0  #: the most rows held at once
        self.offsets = [self.add(t) for t in fixed]
        self.lengths = [len(t) for t in fixed]
        self._fixed = set(self.offsets)

    def reset(self) -> None:
        """Release every track but the fixed ones (the start of an episode)."""
        for at in [a for a in self._held if a not in self._fixed]:
            self.release(at)

    def add(self, track: Track) -> int:
        """Copy a track into the pool; returns its first row."""
        need = len(track)
        if need < 1:
            raise ValueError("a track needs at least one row")
        slot = next((i for i, (_, n) in enumerate(self._free) if n >= need), None)
        if slot is None:
            self._grow(need)
            slot = next(i for i, (_, n) in enumerate(self._free) if n >= need)
        at, n = self._free[slot]
        if n == need:
            del self._free[slot]
        else:
            self._free[slot] = [at + need, n - need]
        self.data[at: at + need] = track.rows
        self._held[at] = need
        self.used += need
        self.peak = max(self.peak, self.used)
        return at

    def release(self, at: int) -> None:
        """Give the rows of the track starting at row ``at`` back to the free list."""
        if at not in self._held:
            raise KeyError(f"no track held at pool row {at}")
        if at in self._fixed:
            raise ValueError(f"the track at pool row {at} is fixed")
        n = self._held.pop(at)
        self.used -= n
        i = next((k for k, (a, _) in enumerate(self._free) if a > at), len(self._free))
        self._free.insert(i, [at, n])
        if i + 1 < len(self._free) and at + n == self._free[i + 1][0]:  # merge with the next range
            self._free[i][1] += self._free.pop(i + 1)[1]
        if i > 0 and self._free[i - 1][0] + self._free[i - 1][1] == at:  # and with the previous one
            self._free[i - 1][1] += self._free.pop(i)[1]

    def _grow(self, need: int) -> None:
        old = len(self.data)
        grown = np.zeros((old + max(need, self.GROW, old // 2), _WIDTH), dtype=DTYPE)
        grown[:old] = self.data
        self.data = grown
        if self._free and self._free[-1][0] + self._free[-1][1] == old:
            self._free[-1][1] += len(grown) - old
        else:
            self._free.append([old, len(grown) - old])

    def gather(self, rows: np.ndarray) -> np.ndarray:
        """Pool rows (..., width) as float64 at the given row indices (...)."""
        return self.data[rows].astype(np.float64)


def flat_from_rows(r: np.ndarray, residual_acc: np.ndarray | None = None,
                   residual_pos: np.ndarray | None = None) -> FlatReference:
    """The controller's reference from gathered pool rows (N, width), plus optional residuals
    on the acceleration and the position setpoint (N, 3)."""
    pos, acc = r[:, BODY], r[:, BODY_ACC]
    if residual_pos is not None:
        pos = pos + residual_pos
    if residual_acc is not None:
        acc = acc + residual_acc
    return FlatReference(pos, r[:, BODY_VEL], acc, r[:, BODY_JERK], r[:, BODY_SNAP], r[:, REF_YAW],
                         r[:, REF_YAW_RATE], r[:, REF_YAW_ACC], r[:, OMEGA_D], r[:, DOMEGA_D])


def nozzle_from_rows(r: np.ndarray) -> np.ndarray:
    return r[..., NOZZLE]


def segment_from_rows(r: np.ndarray) -> np.ndarray:
    return r[..., _SEG].astype(np.int64)
