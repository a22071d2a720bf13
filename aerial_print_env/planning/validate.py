"""Independent checks of a schedule: every rule the scheduler promises, reported as readable violations."""

from __future__ import annotations

from .taskgraph import Schedule, TaskGraph

_TOL = 1e-6


def violations(tg: TaskGraph, schedule: Schedule | None = None, tol: float = _TOL) -> list[str]:
    """What is wrong with ``schedule`` (default: the task graph's chosen one); empty when it is valid."""
    sch = tg.schedule if schedule is None else schedule
    out: list[str] = []
    slots = {s.chunk_id: s for s in sch.slots}
    tasks = {t.id: t for t in tg.tasks}
    if set(slots) != set(tasks):
        return [f"schedule covers chunks {sorted(slots)}, the task graph has {sorted(tasks)}"]
    used = [0.0] * tg.n_uavs
    for cid, s in slots.items():
        t = tasks[cid]
        if not 0 <= s.uav < tg.n_uavs:
            out.append(f"chunk {cid}: UAV {s.uav} is not in the fleet of {tg.n_uavs}")
            continue
        used[s.uav] += t.material_m3
        if s.depart_s < -tol:
            out.append(f"chunk {cid}: departs at {s.depart_s:.6g} s, before time 0")
        if abs(s.end_s - s.start_s - t.print_s) > tol * max(1.0, t.print_s):
            out.append(f"chunk {cid}: printed for {s.end_s - s.start_s:.6g} s, needs {t.print_s:.6g} s")
        fly = t.transit_s[s.uav]
        if s.start_s - s.depart_s < fly - tol or s.return_s - s.end_s < fly - tol:
            out.append(f"chunk {cid}: less time to fly between pad and chunk than the {fly:.6g} s it takes")
        for dep in t.depends_on:
            if s.start_s < slots[dep].end_s - tol:
                out.append(f"chunk {cid} starts at {s.start_s:.6g} s before chunk {dep}, which it rests on,"
                           f" ends at {slots[dep].end_s:.6g} s")
    for q, cap in enumerate(tg.capacities_m3):
        if used[q] > cap * (1 + 1e-9) + 1e-12:
            out.append(f"UAV {q} prints {used[q] * 1e3:.6g} L but carries {cap * 1e3:.6g} L")
    for q, jobs in sch.by_uav().items():
        for a, b in zip(jobs, jobs[1:]):
            if b.depart_s < a.return_s - tol:
                out.append(f"UAV {q} leaves for chunk {b.chunk_id} at {b.depart_s:.6g} s before it is back from"
                           f" chunk {a.chunk_id} at {a.return_s:.6g} s")
    for a, b in tg.conflicts:
        sa, sb = slots[a], slots[b]
        if sa.start_s < sb.end_s - tol and sb.start_s < sa.end_s - tol:
            out.append(f"chunks {a} and {b} are closer than {tg.separation.distance:.3f} m but printed at the"
                       f" same time ({sa.start_s:.6g}-{sa.end_s:.6g} s and {sb.start_s:.6g}-{sb.end_s:.6g} s)")
    if sch.mode == "sequential":
        jobs = sorted(sch.slots, key=lambda s: s.depart_s)
        for a, b in zip(jobs, jobs[1:]):
            if b.depart_s < a.return_s - tol:
                out.append(f"sequential schedule overlaps chunks {a.chunk_id} and {b.chunk_id}")
    return out
