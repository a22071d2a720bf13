"""The fleet's mission: which track each UAV follows, and when it moves on, from the task graph.

Each UAV works through its chunks in the schedule's order. For one chunk it is docked on its pad
(the nozzle ``TAKEOFF_CLEARANCE`` above the ground) until its departure time has come and the
chunk may start: every chunk it rests on is done, and no chunk in conflict with it (too close to
print at the same time, from the task graph) is claimed, printing, or scheduled earlier and not
yet done. (It waits on the ground rather than in the air: hovering over the site, its rotor wake
would blow on the UAVs printing below, ``sim.aero``.) It then climbs to its cruise altitude above
the pad and holds there, the safe point, should another UAV have claimed a conflicting chunk
meanwhile; when the chunk may start it claims the chunk, flies over the chunk's first point,
descends, prints the chunk's track, climbs back to cruise altitude (only then is the chunk done,
so that nobody descends into its path), flies over its pad and lands.

Cruise altitudes are levels above the highest body reference, staggered by more than a UAV's
height so that crossing transits keep clear. A UAV takes the lowest level no other airborne UAV
holds when it takes off and keeps it until it lands: the levels in use grow with the UAVs in the
air at once, not with the fleet (a fixed level per UAV put the 64th of a 64-UAV fleet 88 m above
the part, and its flights up and down took ten minutes each). A chunk whose UAV failed is
abandoned, and so is every chunk that rests on it, directly or not; their UAVs skip them.

Everything per tick is vectorised (one gather of pool rows for the whole fleet); the Python loop
runs only over the UAVs that change phase, at policy-step boundaries.

Memory stays flat in the print's length: a chunk's print track is fetched (built, or loaded from
the disk cache of a :class:`~aerial_print_env.sim.track_store.TrackStore`) into the pool when its
UAV takes off for it and released when the print ends; each transit leg is released when its UAV
moves on to its next track. The pool then holds at most two tracks per UAV (its current one and
the print track it flies to), whatever the number of chunks; before any flight the mission needs
only each chunk's :class:`~aerial_print_env.sim.track_store.TrackSummary`.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import networkx as nx
import numpy as np
from numba import njit

from ..config import Config
from ..planning.taskgraph import TaskGraph
from collections.abc import Mapping

from .legs import leg_duration
from .references import BODY, Track, TrackPool, leg_track
from .track_store import Summaries, highest_body, start_bounds


#: columns of the mission's track block (N, TRACK_WIDTH): each UAV's current reference track in the
#: pool (its first row, the tick it starts at, its rows); the compiled tick reads it (sim.tick)
TRACK_OFFSET, TRACK_START, TRACK_LENGTH = 0, 1, 2
TRACK_WIDTH = 3

class Phase(enum.IntEnum):
    """What a UAV is doing."""

    DOCKED = 0
    TAKEOFF = 1
    HOLD = 2
    APPROACH = 3
    PRINT = 4
    CLIMB_OUT = 5
    RETURN = 6
    FINISHED = 7
    FAILED = 8


(_DOCKED, _TAKEOFF, _HOLD, _APPROACH, _PRINT, _CLIMB_OUT, _RETURN, _FINISHED,
 _FAILED) = (int(p) for p in Phase)


class ChunkState(enum.IntEnum):
    PENDING = 0
    CLAIMED = 1
    PRINTING = 2
    CLIMBING = 3
    DONE = 4
    ABANDONED = 5


@dataclass
class ChunkLog:
    """When a chunk was printed in the episode (s; NaN: not yet)."""

    uav: int
    claim_s: float = float("nan")
    start_s: float = float("nan")
    end_s: float = float("nan")
    done_s: float = float("nan")
    state: ChunkState = ChunkState.PENDING


class Mission:
    """Phases, tracks and chunk states of the fleet for one episode."""

    def __init__(self, config: Config, graph: TaskGraph, pool: TrackPool, tracks: Mapping[int, Track],
                 dt: float) -> None:
        self.cfg = config
        self.graph = graph
        self.pool = pool
        self.tracks = tracks  # fetched one chunk at a time (a TrackStore builds or loads it then)
        self.summary = Summaries(tracks)  # looked up per chunk when needed: no track is built here
        self.print_offset: dict[int, int] = {}  # chunk id -> first pool row of its print track, while fetched
        self.dt = dt
        self.n = graph.n_uavs
        fleet = config.fleet
        from ..flight.trajectory import TAKEOFF_CLEARANCE

        arm = fleet.arm
        hang = arm.length_to_joint + arm.length_to_nozzle
        pads = np.asarray(graph.pads, dtype=float)
        self.docks = pads + np.array([0.0, 0.0, TAKEOFF_CLEARANCE + hang])
        top = highest_body(tracks)
        stagger = hang + 2 * fleet.uav.rotor_radius + 0.1
        #: the cruise levels (m), lowest first: at most one per UAV (each airborne UAV holds one)
        self.cruise_z = top + fleet.uav.rotor_radius + 0.2 + stagger * np.arange(self.n)
        self.dag = graph.graph()
        self.conflicts: dict[int, set[int]] = {t.id: set() for t in graph.tasks}
        for a, b in graph.conflicts:
            self.conflicts[a].add(b)
            self.conflicts[b].add(a)
        self.slots = {s.chunk_id: s for s in graph.schedule.slots}
        self.jobs_template = {u: [s.chunk_id for s in slots] for u, slots in graph.schedule.by_uav().items()}
        self._transit: dict[tuple[int, int], float] = {}  # by chunk and cruise level
        self._bound: dict[tuple[int, int], float] = {}  # transit_bound by chunk and cruise level
        self._holds: dict[bytes, Track] = {}  # hold tracks by point (the docks: every reset holds there)
        self.reset()

    def free_level(self) -> int:
        """The lowest cruise level no airborne UAV holds: the one a UAV taking off now gets."""
        held = set(self.level[self.level >= 0].tolist())
        return next(k for k in range(self.n) if k not in held)

    def _level(self, u: int) -> int:
        """UAV ``u``'s cruise level: the one it holds while airborne, else the one it would get now."""
        k = int(self.level[u])
        return k if k >= 0 else self.free_level()

    def cruise(self, u: int) -> float:
        """UAV ``u``'s cruise altitude (m), at :meth:`_level`."""
        return float(self.cruise_z[self._level(u)])

    def transit_estimate(self, cid: int) -> float:
        """How long chunk ``cid``'s UAV flies from its pad to the chunk's start (s), at rest at each
        turn, at the cruise level it holds or would get now: it takes off this much before the
        chunk's scheduled start (needs the chunk's track)."""
        key = (cid, self._level(self.slots[cid].uav))
        if key not in self._transit:
            u, z = self.slots[cid].uav, float(self.cruise_z[key[1]])
            start = np.array(self.summary[cid].start_body)
            hold = np.array([*self.docks[u][:2], z])
            over = np.array([*start[:2], z])
            self._transit[key] = self._legs_time(
                [np.linalg.norm(hold - self.docks[u]), np.linalg.norm(over - hold), np.linalg.norm(start - over)])
        return self._transit[key]

    def transit_bound(self, cid: int) -> float:
        """An upper bound on :meth:`transit_estimate` at the same cruise level, from where the chunk's
        toolpath starts (no track built): a docked UAV first wakes this long before its chunk, and
        only then is its track built."""
        key = (cid, self._level(self.slots[cid].uav))
        if key not in self._bound:  # asked every step while a woken UAV waits on its pad for its chunk
            u, z = self.slots[cid].uav, float(self.cruise_z[key[1]])
            xy, slack, low = start_bounds(self.tracks, cid)
            horizontal = float(np.linalg.norm(xy - self.docks[u][:2])) + slack
            self._bound[key] = self._legs_time([z - self.docks[u][2], horizontal, max(0.0, z - low)])
        return self._bound[key]

    def _legs_time(self, lengths: list[float]) -> float:
        fl = self.cfg.flight
        return float(sum(leg_duration(x, fl.max_velocity, fl.max_acceleration) for x in lengths))

    # -- episode state ---------------------------------------------------------------------
    def reset(self) -> None:
        self.pool.reset()
        self.print_offset = {}
        n = self.n
        self._leg = np.full(n, -1, dtype=np.int64)  # first pool row of the transit leg each UAV holds
        self._print = np.full(n, -1, dtype=np.int64)  # first pool row of the print track each UAV fetched
        self.phase = np.full(n, Phase.DOCKED, dtype=np.int64)
        self.level = np.full(n, -1, dtype=np.int64)  # the cruise level each airborne UAV holds (-1: none)
        self.track = np.zeros((n, TRACK_WIDTH), dtype=np.int64)
        self.track[:, TRACK_LENGTH] = 1
        # named views of the block's columns (written in place, so the block stays current)
        self.offset, self.start_tick, self.length = (self.track[:, c] for c in (TRACK_OFFSET, TRACK_START,
                                                                                TRACK_LENGTH))
        self.chunk = np.full(n, -1, dtype=np.int64)
        self.jobs = {u: list(self.jobs_template.get(u, [])) for u in range(n)}
        self.log = {cid: ChunkLog(uav=s.uav) for cid, s in self.slots.items()}
        self.wake = np.zeros(n)  # when a docked UAV next needs looking at, s
        for u in range(n):
            self._hold_at(u, self.docks[u], 0)
            if not self.jobs[u]:
                self.phase[u] = Phase.FINISHED

    def start_printing(self, u: int, cid: int, row: int) -> None:
        """Begin the episode with UAV ``u`` already printing chunk ``cid`` at row ``row`` of its track."""
        rows = self.summary[cid].rows
        if not 0 <= row < rows:
            raise ValueError(f"row {row} is outside chunk {cid}'s track of {rows} rows")
        self._fetch(u, cid)
        self._release_leg(u)
        self.offset[u] = self.print_offset[cid]
        self.length[u] = rows
        self.start_tick[u] = -row
        self.phase[u] = Phase.PRINT
        self.level[u] = self.free_level()
        self.chunk[u] = cid
        for dep in nx.ancestors(self.dag, cid):
            self.log[dep].state = ChunkState.DONE
        self.log[cid].state = ChunkState.PRINTING
        self.log[cid].start_s = 0.0
        if cid in self.jobs[u]:
            while self.jobs[u] and self.jobs[u][0] != cid:
                self.jobs[u].pop(0)

    def _fetch(self, u: int, cid: int) -> None:
        """Bring chunk ``cid``'s print track into the pool for UAV ``u`` (built or loaded now)."""
        if cid not in self.print_offset:
            self.print_offset[cid] = self.pool.add(self.tracks[cid])
        self._print[u] = self.print_offset[cid]

    def _drop_print(self, u: int) -> None:
        """Release the print track UAV ``u`` fetched, unless it is the track the UAV follows now."""
        at = int(self._print[u])
        if at < 0 or at == int(self.offset[u]):
            return
        self.pool.release(at)
        self.print_offset = {c: a for c, a in self.print_offset.items() if a != at}
        self._print[u] = -1

    def _release_leg(self, u: int) -> None:
        if self._leg[u] >= 0:
            self.pool.release(int(self._leg[u]))
            self._leg[u] = -1

    def _follow(self, u: int, track: Track, tick: int) -> None:
        """UAV ``u`` follows a new transit leg from ``tick``; the leg it leaves is released."""
        self._release_leg(u)
        self.offset[u] = self._leg[u] = self.pool.add(track)
        self.length[u] = len(track)
        self.start_tick[u] = tick

    def _hold_at(self, u: int, point: np.ndarray, tick: int) -> None:
        key = np.asarray(point, dtype=float).tobytes()
        track = self._holds.get(key)
        if track is None:  # the same rows for the same point (the pool copies them)
            if len(self._holds) >= 64:
                self._holds.clear()
            track = self._holds[key] = leg_track(point, point, self.cfg, self.dt, hold=0.0)
        self._follow(u, track, tick)
        self.length[u] = 1

    def _legs(self, u: int, points: list[np.ndarray], tick: int) -> None:
        parts = [leg_track(a, b, self.cfg, self.dt) for a, b in zip(points[:-1], points[1:])
                 if np.linalg.norm(b - a) > 1e-9]
        if not parts:
            self._hold_at(u, points[-1], tick)
            return
        self._follow(u, Track(np.concatenate([p.rows for p in parts])), tick)

    # -- per tick ----------------------------------------------------------------------------
    def rows(self, tick: int) -> np.ndarray:
        """Pool row of every UAV's reference at ``tick`` (N,), clamped to its track."""
        return self.offset + np.minimum(np.maximum(tick - self.start_tick, 0), self.length - 1)

    @property
    def flying(self) -> np.ndarray:
        return (self.phase != _DOCKED) & (self.phase != _FINISHED) & (self.phase != _FAILED)

    # -- chunk logic -------------------------------------------------------------------------
    def _ready(self, cid: int) -> bool:
        for dep in self.dag.predecessors(cid):
            if self.log[dep].state != ChunkState.DONE:
                return False
        mine = self.slots[cid].start_s
        for other in self.conflicts[cid]:
            st = self.log[other].state
            if st in (ChunkState.CLAIMED, ChunkState.PRINTING, ChunkState.CLIMBING):
                return False
            if st == ChunkState.PENDING and self.slots[other].start_s < mine:
                return False
        return True

    def abandon_from(self, cid: int) -> list[int]:
        """Abandon a chunk and everything resting on it; returns the abandoned ids."""
        gone = [cid, *nx.descendants(self.dag, cid)]
        out = []
        for c in gone:
            if self.log[c].state not in (ChunkState.DONE, ChunkState.ABANDONED):
                self.log[c].state = ChunkState.ABANDONED
                out.append(c)
        return out

    def fail(self, u: int) -> list[int]:
        """UAV ``u`` has failed: its current and future chunks are abandoned."""
        self.phase[u] = Phase.FAILED
        abandoned = []
        cur = int(self.chunk[u])
        if cur >= 0 and self.log[cur].state != ChunkState.DONE:
            abandoned += self.abandon_from(cur)
        for c in self.jobs[u]:
            abandoned += self.abandon_from(c)
        self.jobs[u] = []
        self.chunk[u] = -1
        self.level[u] = -1  # a wreck cruises nowhere: its level is free
        self._drop_print(u)
        self.wake[:] = 0.0  # jobs may have been abandoned: every docked UAV looks again
        return abandoned

    def update(self, tick: int, t: float) -> list[tuple[int, str, int]]:
        """Advance phases at a policy-step boundary; returns events (uav, what, chunk)."""
        events: list[tuple[int, str, int]] = []
        # only UAVs whose track ended, or who wait on a time or a condition, can change phase; a
        # docked UAV only once its wake time has come (``fail`` resets every wake time); most
        # steps nobody is due, which one compiled call tells
        if not any_due(self.phase, self.start_tick, self.length, self.wake, int(tick), float(t)):
            return events
        # (Python lists: for a fleet's handful this beats a dozen small numpy operations)
        phase, start, length, wake = (self.phase.tolist(), self.start_tick.tolist(), self.length.tolist(),
                                      self.wake.tolist())
        due = [u for u in range(self.n) if (t + 1e-9 >= wake[u] if phase[u] == _DOCKED else (
            phase[u] != _FINISHED and phase[u] != _FAILED and (tick - start[u] >= length[u] - 1 or phase[u] == _HOLD)))]
        if not due:
            return events
        done = [tick - s >= ln - 1 for s, ln in zip(start, length)]
        for u in due:
            ph = int(self.phase[u])
            if ph in (_FAILED, _FINISHED):
                continue
            # skip abandoned jobs
            while self.jobs[u] and self.log[self.jobs[u][0]].state == ChunkState.ABANDONED:
                self.jobs[u].pop(0)
            if ph == _DOCKED:
                if not self.jobs[u]:
                    self.phase[u] = _FINISHED
                    events.append((u, "finished", -1))
                    continue
                cid = self.jobs[u][0]
                # first woken by the bound, without the chunk's track; from then on the exact estimate
                # (leg_duration grows with distance, so the bound wakes it no later than that would)
                soon = t + 1e-9 >= self.slots[cid].start_s - self.transit_bound(cid)
                self.wake[u] = self.slots[cid].start_s - (self.transit_estimate(cid) if soon else
                                                          self.transit_bound(cid))
                # it waits on its pad, not in the air, until the chunk may start: hovering over the
                # site, its wake would blow on the UAVs printing below (sim.aero's downwash)
                if t + 1e-9 >= self.wake[u] and self._ready(cid):
                    self.level[u] = self.free_level()
                    hold = np.array([*self.docks[u][:2], self.cruise(u)])
                    self._legs(u, [self.docks[u], hold], tick)
                    self.phase[u] = _TAKEOFF
                    self.chunk[u] = cid
                    self._fetch(u, cid)  # the chunk's track: needed once it is over the chunk
                    events.append((u, "takeoff", cid))
            elif ph == _TAKEOFF and done[u]:
                self.phase[u] = _HOLD
                events.append((u, "hold", int(self.chunk[u])))
            elif ph == _HOLD:
                cid = int(self.chunk[u])
                if self.log[cid].state == ChunkState.ABANDONED or not self.jobs[u]:
                    self._go_home(u, tick)
                    events.append((u, "return", cid))
                elif self._ready(cid):
                    start = np.array(self.summary[cid].start_body)
                    here = self.pool.data[self.rows(tick)[u], BODY].copy()
                    over = np.array([*start[:2], self.cruise(u)])
                    self._legs(u, [here, over, start], tick)
                    self.phase[u] = _APPROACH
                    self.log[cid].state = ChunkState.CLAIMED
                    self.log[cid].claim_s = t
                    events.append((u, "approach", cid))
            elif ph == _APPROACH and done[u]:
                cid = int(self.chunk[u])
                self._release_leg(u)
                self.offset[u] = self.print_offset[cid]
                self.length[u] = self.summary[cid].rows
                self.start_tick[u] = tick
                self.phase[u] = _PRINT
                self.log[cid].state = ChunkState.PRINTING
                self.log[cid].start_s = t
                events.append((u, "print", cid))
            elif ph == _PRINT and done[u]:
                cid = int(self.chunk[u])
                end = np.array(self.summary[cid].end_body)
                self._legs(u, [end, np.array([*end[:2], self.cruise(u)])], tick)
                self._drop_print(u)  # printed: its rows go back to the pool
                self.phase[u] = _CLIMB_OUT
                self.log[cid].state = ChunkState.CLIMBING
                self.log[cid].end_s = t
                events.append((u, "printed", cid))
            elif ph == _CLIMB_OUT and done[u]:
                cid = int(self.chunk[u])
                self.log[cid].state = ChunkState.DONE
                self.log[cid].done_s = t
                self.jobs[u].pop(0)
                events.append((u, "done", cid))
                self._go_home(u, tick)
            elif ph == _RETURN and done[u]:
                self._hold_at(u, self.docks[u], tick)
                self.phase[u] = _DOCKED
                self.level[u] = -1  # landed: its level is free
                self.chunk[u] = -1
                self.wake[u] = 0.0
                events.append((u, "docked", -1))
        return events

    def _go_home(self, u: int, tick: int) -> None:
        here = self.pool.data[self.rows(tick)[u], BODY].copy()
        up = np.array([*here[:2], self.cruise(u)])
        over = np.array([*self.docks[u][:2], self.cruise(u)])
        self._legs(u, [here, up, over, self.docks[u]], tick)
        self._drop_print(u)  # a chunk given up before its print (abandoned)
        self.phase[u] = _RETURN

    @property
    def all_done(self) -> bool:
        return bool(np.all((self.phase == Phase.FINISHED) | (self.phase == Phase.FAILED)))


@njit("boolean(int64[:], int64[:], int64[:], float64[:], int64, float64)", cache=True, nogil=True)
def any_due(phase, start_tick, length, wake, tick, t):  # noqa: ANN001, ANN201
    """Whether some UAV may change phase at this step (:meth:`Mission.update`'s test, per UAV): a
    docked one whose wake time has come, or one in flight whose track ended or who holds."""
    for u in range(phase.shape[0]):
        p = phase[u]
        if p == _DOCKED:
            if t + 1e-9 >= wake[u]:
                return True
        elif p != _FINISHED and p != _FAILED and (tick - start_tick[u] >= length[u] - 1 or p == _HOLD):
            return True
    return False
