"""Settings of the fleet scheduler: parallel or the paper's sequential order, transits, tolerances.

Every search here is bounded by work, not by time, so that a schedule never depends on the machine's
speed: branch-and-bound nodes for the bin packing, evaluated schedules for the searches. Wall-clock
caps (``pack_time_limit_s``, ``search_time_limit_s``) are explicit opt-ins only (0, the default, is off),
as ``search.time_limit_s`` is for the chunker.
"""

from __future__ import annotations

from dataclasses import dataclass

from .schema import bounded, choice


@dataclass(frozen=True)
class ScheduleConfig:
    """How the task graph is scheduled on the fleet.

    The clearance between concurrently printing UAVs is ``fleet.safety_margin``; the separation
    distance itself is derived from the airframe and arm (see ``geometry.separation``).
    """

    mode: str = choice("parallel", ("parallel", "sequential"),
                       doc="parallel: list scheduling on the DAG; sequential: the paper's in-order, one at a time")
    transit_speed: float = bounded(0.5, lo=0.0, lo_open=True, doc="cruise speed between home pad and chunk, m/s")
    print_time: str = choice("gcode", ("gcode", "flown"),
                             doc="print time of a sliced chunk: gcode (path length over feed) or flown (the"
                                 " timed nozzle reference: corners and accelerations included, slower to plan)")
    max_body_tilt_deg: float = bounded(10.0, lo=0.0, hi=45.0,
                                       doc="largest body tilt while printing, widens the arm's reach, degrees")
    ignore_separation: bool = False  # studies only: any two chunks may print at once (unsafe)
    rotor_clearance: str = choice("report", ("report", "order"),
                                  doc="sliced plans: the chunks whose material would rise into the rotors of a"
                                      " neighbour's UAV (planning.clearance) are reported, or ordered: such a"
                                      " neighbour prints after the chunk it would block (pairs that block each"
                                      " other are refused, naming the arm that would clear them)")
    plane_tol: float = bounded(1e-6, lo=0.0, lo_open=True,
                               doc="a face lies on a cut plane when its vertices are this close to it, m"
                                   " (at least 1e-6 of the part's size)")
    contact_area_tol: float = bounded(1e-6, lo=0.0,
                                      doc="two chunks rest on each other when their cut faces overlap by more, m^2")
    pack_node_limit: int = bounded(1_000_000, lo=1, hi=10**9,
                                   doc="branch-and-bound nodes of the exact bin packing that finds a first"
                                       " assignment (undecided past it: an error naming the count)")
    check_node_limit: int = bounded(20_000, lo=1, hi=10**9,
                                    doc="branch-and-bound nodes of each check, while the list scheduler picks"
                                        " UAVs, that the chunks left still fit the tanks (undecided: no)")
    pack_time_limit_s: float = bounded(0.0, lo=0.0,
                                       doc="opt-in wall-clock bound on each bin packing, s, instead of the node"
                                           " limits; 0: off (the default). With it on, the schedule depends on"
                                           " the machine's speed")
    search_evaluations: int = bounded(3000, lo=0, hi=10_000_000,
                                      doc="schedules the assignment local search may evaluate (0: no search)")
    priority_passes: int = bounded(200, lo=0, hi=1_000_000,
                                   doc="seeded random perturbations of the critical-path priority tried (0: none)")
    parallel_passes: int = bounded(100, lo=0, hi=1_000_000,
                                   doc="schedules of the parallel scheme tried (at each event, a heaviest set of"
                                       " ready chunks that may print together starts; seeded random weights)"
                                       " besides the list schedules (0: none)")
    order_evaluations: int = bounded(3000, lo=0, hi=10_000_000,
                                     doc="schedules the local search over the priority order may evaluate"
                                         " (0: none)")
    order_temperature_s: float = bounded(0.0, lo=0.0,
                                         doc="initial temperature of the order search's simulated annealing, s"
                                             " (a move that lengthens the makespan by d is kept with probability"
                                             " exp(-d / T), T cooling linearly to 0); 0: plain descent")
    order_window: int = bounded(0, lo=0, hi=1_000_000,
                                doc="the order search moves a chunk at most this many places (0: anywhere)")
    order_critical_share: float = bounded(0.0, lo=0.0, hi=1.0,
                                          doc="share of the order search's moves taken along the current"
                                              " schedule's critical chain (a chunk that waits for"
                                              " conflicting ones goes before them in the order, or one of"
                                              " them after it), the rest random; 0: random moves only")
    order_uavs: str = choice("fixed", ("fixed", "free"),
                             doc="UAVs in the order search: free (each decoded schedule gives every chunk the"
                                 " nearest UAV free when it can start, within the tanks) or fixed (the"
                                 " assignment search's)")
    order_restarts: int = bounded(1, lo=1, hi=10_000,
                                  doc="order searches one after another, each from the best schedule so far"
                                      " (seeds seed, seed + 1, ...; with annealing, each one reheats)")
    seed: int = bounded(0, lo=0, doc="seed of the priority perturbations and of the order search")
    search_time_limit_s: float = bounded(0.0, lo=0.0,
                                         doc="opt-in wall-clock cap on the assignment search, s; 0: off (the"
                                             " default: search_evaluations bounds it). Reaching it makes the"
                                             " schedule depend on the machine's speed")
