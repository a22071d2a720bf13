"""From a chunk plan and a config to the task graph and its fleet schedule."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import networkx as nx
import numpy as np
from tqdm.auto import tqdm

from ..config import Config, ScheduleConfig
from ..config.fleet import FleetConfig
from ..geometry.plan import ChunkPlan
from ..slicing.toolpath import Toolpath
from .assignment import PackLimit, exact_assignment, improve, packable, quick_packable
from .dependencies import build_dependency_graph, check_print_order, print_order
from .durations import approach_point, estimate_print_time, print_time_flown, print_time_from_toolpath, transit_times
from .errors import PlanningError
from .problem import Problem
from .bounds import conflict_priority, lower_bound
from .parallel_sgs import randomised_parallel
from .schedule import Timing, list_schedule, order_search, perturbed_schedule, sequential_schedule
from ..geometry.separation import Separation, conflict_pairs, footprint, footprint_distances, separation
from .taskgraph import ChunkTask, Schedule, Slot, TaskGraph


def _slots(ids: list[int], t: Timing) -> tuple[Slot, ...]:
    return tuple(
        Slot(cid, int(t.uav[i]), float(t.depart[i]), float(t.start[i]), float(t.end[i]), float(t.ret[i]))
        for i, cid in enumerate(ids)
    )


@dataclass(frozen=True, eq=False)
class _Prepared:
    """The plan in index form (print order) with what the task graph reports besides the schedule."""

    ids: list[int]
    graph: nx.DiGraph
    problem: Problem
    approach: np.ndarray
    pads: np.ndarray
    pairs: tuple[tuple[int, int], ...]
    sep: Separation


def _prepare(plan: ChunkPlan, cfg: Config, toolpaths: Mapping[int, Toolpath] | None) -> _Prepared:
    """Dependencies, material, durations, transits and conflicts of every chunk."""
    sc, fleet = cfg.schedule, cfg.fleet
    graph = build_dependency_graph(plan, sc.plane_tol, sc.contact_area_tol)
    ids = print_order(plan)
    check_print_order(graph, ids)
    if toolpaths and sc.rotor_clearance == "order":
        ids = clearance_order(graph, ids, toolpaths, fleet)
    index = {cid: i for i, cid in enumerate(ids)}
    chunks = [plan.chunk(cid) for cid in ids]
    material = np.array([c.volume_m3 * cfg.search.material_factor for c in chunks])
    if toolpaths:
        missing = sorted(set(ids) - set(toolpaths))
        if missing:
            raise PlanningError(f"toolpaths given for some chunks but not for chunks {missing}")
        if sc.print_time == "flown":
            print_s = np.array([print_time_flown(toolpaths[cid], fleet, cfg.flight) for cid in ids])
        else:
            print_s = np.array([print_time_from_toolpath(toolpaths[cid]) for cid in ids])
    else:
        print_s = np.array([estimate_print_time(m, cfg.slicer) for m in material])
    approach = np.array([approach_point(c.mesh, cfg.flight.approach_height) for c in chunks])
    pads = np.array(fleet.pad_positions())
    sep = separation(fleet, plan.phi_max, sc.max_body_tilt_deg)
    dist = footprint_distances([footprint(c.mesh) for c in chunks])
    pairs = () if sc.ignore_separation else conflict_pairs(dist, sep.distance)
    neighbours: list[set[int]] = [set() for _ in ids]
    for i, j in pairs:
        neighbours[i].add(j)
        neighbours[j].add(i)
    problem = Problem(
        print_s=print_s, transit_s=transit_times(approach, pads, sc.transit_speed), material_m3=material,
        capacities_m3=np.array(fleet.capacities_m3),
        preds=tuple(tuple(sorted(index[a] for a in graph.predecessors(cid))) for cid in ids),
        conflicts=tuple(frozenset(s) for s in neighbours),
    )
    return _Prepared(ids, graph, problem, approach, pads, pairs, sep)


def clearance_order(graph: nx.DiGraph, ids: list[int], toolpaths: Mapping[int, Toolpath], fleet: FleetConfig
                    ) -> list[int]:
    """Add to ``graph`` an edge a -> b (kind ``clearance``) for every chunk b whose material would
    rise into the rotors of the UAV printing a, if b were printed first (planning.clearance), and
    return the print order ``ids`` made topological for them (the nearest to it); pairs that block
    each other, or a cycle of such edges, are refused."""
    from .clearance import extruding_points, rotor_clearance

    clr = rotor_clearance(extruding_points(toolpaths), fleet)
    if clr.mutual:
        a, b = clr.mutual[0]
        raise PlanningError(
            f"{len(clr.mutual)} chunk pairs block each other's UAVs (schedule.rotor_clearance: order), e.g."
            f" chunks {a} and {b}: each rises {min(clr.blocking[(a, b)], clr.blocking[(b, a)]):.3f} m or more above"
            f" the other within the rotors' reach of {clr.reach_m:.3f} m, and the rotors hang"
            f" {clr.clear_m:.3f} m above the nozzle; an arm of {clr.arm_needed_m(fleet.uav.rotor_radius):.2f} m"
            " would clear them (fleet.arm), or use schedule.rotor_clearance: report")
    for a, b in clr.blocking:
        if not graph.has_edge(a, b):
            graph.add_edge(a, b, kind="clearance")
    if not nx.is_directed_acyclic_graph(graph):
        cycle = [e[0] for e in nx.find_cycle(graph)]
        raise PlanningError(f"the rests-on and rotor-clearance edges form a cycle over chunks {cycle}: no print"
                            " order lets every UAV clear the chunks printed before it")
    pos = {cid: i for i, cid in enumerate(ids)}
    return list(nx.lexicographical_topological_sort(graph, key=pos.__getitem__))


def _check_limit(sc: ScheduleConfig) -> PackLimit:
    """The bound on each "do the chunks left still fit" check: nodes, or the opt-in seconds (at most 1 s)."""
    return PackLimit(sc.check_node_limit, min(sc.pack_time_limit_s, 1.0))


def _assign(problem: Problem, own: tuple[int, ...], mode: str, sc: ScheduleConfig,
            on_eval: Callable[[], None]) -> tuple[tuple[int, ...], int]:
    """The assignment with the shortest schedule found, and the number of schedules evaluated."""
    starts = [exact_assignment(problem, PackLimit(sc.pack_node_limit, sc.pack_time_limit_s))]
    if all(0 <= q < problem.k for q in own):
        starts.append(own)
    if mode == "parallel":
        check = packable(problem, _check_limit(sc))
        try:
            starts.append(tuple(int(q) for q in list_schedule(problem, packable=check).uav))
        except ValueError:
            pass  # the greedy can strand material; the exact packing above still stands

    def objective(a: tuple[int, ...]) -> tuple[float, float]:
        on_eval()
        if mode == "parallel":
            t = list_schedule(problem, a)
            return t.makespan, float(t.end.sum())
        return sequential_schedule(problem, a).makespan, 0.0

    best, _, evaluations = improve(problem, objective, starts, sc.search_evaluations, sc.search_time_limit_s)
    return best, evaluations


def build_task_graph(
    plan: ChunkPlan,
    config: Config | None = None,
    toolpaths: Mapping[int, Toolpath] | None = None,
    *,
    mode: str | None = None,
    progress: bool = False,
) -> TaskGraph:
    """The rests-on DAG of ``plan``, each chunk's UAV and its start and end times.

    ``toolpaths`` (chunk id -> Toolpath, all chunks or none) gives G-code print times; without
    them print times are estimated from the material. ``mode`` overrides ``config.schedule.mode``;
    ``progress`` shows a bar over the schedules evaluated.
    """
    cfg = Config() if config is None else config
    sc = cfg.schedule
    mode = sc.mode if mode is None else mode
    if mode not in ("parallel", "sequential"):
        raise PlanningError(f"schedule mode must be 'parallel' or 'sequential', got {mode!r}")
    prep = _prepare(plan, cfg, toolpaths)
    problem, ids = prep.problem, prep.ids
    passes = sc.priority_passes if mode == "parallel" else 0
    passes += sc.parallel_passes if mode == "parallel" else 0
    orders = sc.order_evaluations * sc.order_restarts if mode == "parallel" else 0
    with tqdm(total=sc.search_evaluations + passes + orders, desc="scheduling", unit="schedule",
              disable=not progress, leave=False) as bar:
        best, evaluations = _assign(problem, tuple(plan.chunk(cid).uav for cid in ids), mode, sc,
                                    lambda: bar.update(1))
        bar.reset(total=passes + orders)
        sequential = sequential_schedule(problem, best)
        chosen = sequential
        if mode == "parallel":
            priority = conflict_priority(problem)
            chosen = perturbed_schedule(problem, best, sc.priority_passes, sc.seed, on_pass=lambda: bar.update(1),
                                        bases=(priority,))
            check = quick_packable(problem, _check_limit(sc))
            scheme = randomised_parallel(problem, priority, sc.parallel_passes, sc.seed, packable=check,
                                         on_pass=lambda: bar.update(1))
            if scheme is not None and scheme.makespan < chosen.makespan:
                chosen = scheme  # the order search below goes on from its order
            fixed = best if sc.order_uavs == "fixed" else None
            for r in range(sc.order_restarts):  # each search goes on from the best schedule so far
                found = order_search(problem, fixed, chosen, sc.order_evaluations, sc.seed + r,
                                     on_eval=lambda: bar.update(1), packable=check,
                                     temperature_s=sc.order_temperature_s, window=sc.order_window,
                                     critical_share=sc.order_critical_share)
                if found.makespan < chosen.makespan:
                    chosen = found
            if chosen.makespan > sequential.makespan:
                chosen = sequential  # one at a time is itself a valid parallel schedule
    durations = ("flown" if sc.print_time == "flown" else "toolpath") if toolpaths else "estimate"
    return _task_graph(plan, cfg, prep, mode, chosen, sequential, evaluations, durations)


def _task_graph(plan: ChunkPlan, cfg: Config, prep: _Prepared, mode: str, chosen: Timing, sequential: Timing,
                evaluations: int, durations: str) -> TaskGraph:
    ids, problem, graph = prep.ids, prep.problem, prep.graph
    index = {cid: i for i, cid in enumerate(ids)}
    tasks = []
    for i, cid in enumerate(ids):
        c = plan.chunk(cid)
        tasks.append(ChunkTask(
            id=cid, order=c.order, volume_m3=float(c.volume_m3), material_m3=float(problem.material_m3[i]),
            print_s=float(problem.print_s[i]), transit_s=tuple(float(x) for x in problem.transit_s[i]),
            depends_on=tuple(sorted(graph.predecessors(cid), key=index.__getitem__)),
            ground=bool(graph.nodes[cid]["ground"]),
            extent_lo=_vec3(c.mesh.bounds[0]), extent_hi=_vec3(c.mesh.bounds[1]), approach=_vec3(prep.approach[i]),
        ))
    return TaskGraph(
        tasks=tuple(tasks),
        edges=tuple(sorted(graph.edges, key=lambda e: (index[e[0]], index[e[1]]))),
        conflicts=tuple((ids[i], ids[j]) for i, j in prep.pairs),
        schedule=Schedule(mode, _slots(ids, chosen)),
        sequential=Schedule("sequential", _slots(ids, sequential)),
        bound=lower_bound(problem),
        separation=prep.sep,
        capacities_m3=tuple(float(c) for c in cfg.fleet.capacities_m3),
        pads=tuple(_vec3(p) for p in prep.pads),
        durations=durations,
        evaluations=evaluations,
    )


def _vec3(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))
