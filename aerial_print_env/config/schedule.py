"""Settings of the fleet scheduler: parallel or the paper's sequential order, transits, tolerances."""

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
    plane_tol: float = bounded(1e-6, lo=0.0, lo_open=True,
                               doc="a face lies on a cut plane when its vertices are this close to it, m"
                                   " (at least 1e-6 of the part's size)")
    contact_area_tol: float = bounded(1e-6, lo=0.0,
                                      doc="two chunks rest on each other when their cut faces overlap by more, m^2")
    pack_time_limit_s: float = bounded(10.0, lo=0.0, lo_open=True, doc="time limit of the exact bin packing")
    search_evaluations: int = bounded(3000, lo=0, hi=10_000_000,
                                      doc="schedules the assignment local search may evaluate (0: no search)")
    priority_passes: int = bounded(200, lo=0, hi=1_000_000,
                                   doc="seeded random perturbations of the critical-path priority tried (0: none)")
    order_evaluations: int = bounded(3000, lo=0, hi=10_000_000,
                                     doc="schedules the local search over the priority order may evaluate"
                                         " (0: none)")
    order_temperature_s: float = bounded(0.0, lo=0.0,
                                         doc="initial temperature of the order search's simulated annealing, s"
                                             " (a move that lengthens the makespan by d is kept with probability"
                                             " exp(-d / T), T cooling linearly to 0); 0: plain descent")
    order_window: int = bounded(0, lo=0, hi=1_000_000,
                                doc="the order search moves a chunk at most this many places (0: anywhere)")
    order_uavs: str = choice("fixed", ("fixed", "free"),
                             doc="UAVs in the order search: free (each decoded schedule gives every chunk the"
                                 " nearest UAV free when it can start, within the tanks) or fixed (the"
                                 " assignment search's)")
    order_restarts: int = bounded(1, lo=1, hi=10_000,
                                  doc="order searches one after another, each from the best schedule so far"
                                      " (seeds seed, seed + 1, ...; with annealing, each one reheats)")
    seed: int = bounded(0, lo=0, doc="seed of the priority perturbations and of the order search")
    search_time_limit_s: float = bounded(60.0, lo=0.0, lo_open=True,
                                         doc="safety cap on the local search; reaching it makes results"
                                             " speed-dependent")
