"""The planning stage's product: the task graph with its fleet schedule, as plain frozen values.

Written as ``schedule.json`` and read back into the same objects; the simulator runs episodes
from it (which UAV flies to which chunk, when it leaves its pad, when it prints, when it is back).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import networkx as nx

from .bounds import LowerBound
from ..geometry.separation import Separation

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class ChunkTask:
    """One chunk as a job: what it rests on, its material, its print time and where it is."""

    id: int
    order: int
    volume_m3: float
    material_m3: float
    print_s: float
    transit_s: tuple[float, ...]
    depends_on: tuple[int, ...]
    ground: bool
    extent_lo: Vec3
    extent_hi: Vec3
    approach: Vec3


@dataclass(frozen=True)
class Slot:
    """When a chunk is printed and by whom: leave the pad, start and end printing, land (s)."""

    chunk_id: int
    uav: int
    depart_s: float
    start_s: float
    end_s: float
    return_s: float

    def to_json(self) -> dict:
        return {"uav": self.uav, "depart_s": self.depart_s, "start_s": self.start_s, "end_s": self.end_s,
                "return_s": self.return_s}


@dataclass(frozen=True)
class Schedule:
    """A timed assignment of every chunk (slots in print order)."""

    mode: str
    slots: tuple[Slot, ...]

    @property
    def makespan_s(self) -> float:
        """When the last UAV is back on its pad, s."""
        return max((s.return_s for s in self.slots), default=0.0)

    def slot(self, chunk_id: int) -> Slot:
        for s in self.slots:
            if s.chunk_id == chunk_id:
                return s
        raise KeyError(f"no chunk {chunk_id} in the schedule")

    def by_uav(self) -> dict[int, list[Slot]]:
        """Each UAV's slots, by print start."""
        out: dict[int, list[Slot]] = {}
        for s in sorted(self.slots, key=lambda s: s.start_s):
            out.setdefault(s.uav, []).append(s)
        return out


@dataclass(frozen=True)
class TaskGraph:
    """Chunks, the rests-on edges, the conflicts, and the chosen and the sequential schedules."""

    tasks: tuple[ChunkTask, ...]
    edges: tuple[tuple[int, int], ...]
    conflicts: tuple[tuple[int, int], ...]
    schedule: Schedule
    sequential: Schedule
    bound: LowerBound
    separation: Separation
    capacities_m3: tuple[float, ...]
    pads: tuple[Vec3, ...]
    durations: str = "estimate"
    evaluations: int = 0

    @property
    def mode(self) -> str:
        return self.schedule.mode

    @property
    def n_uavs(self) -> int:
        return len(self.capacities_m3)

    @property
    def makespan_s(self) -> float:
        return self.schedule.makespan_s

    @property
    def sequential_makespan_s(self) -> float:
        return self.sequential.makespan_s

    @property
    def lower_bound_s(self) -> float:
        return self.bound.value

    @property
    def assignment(self) -> dict[int, int]:
        """Chunk id -> UAV index."""
        return {s.chunk_id: s.uav for s in self.schedule.slots}

    @property
    def start_s(self) -> dict[int, float]:
        return {s.chunk_id: s.start_s for s in self.schedule.slots}

    @property
    def end_s(self) -> dict[int, float]:
        return {s.chunk_id: s.end_s for s in self.schedule.slots}

    def task(self, chunk_id: int) -> ChunkTask:
        for t in self.tasks:
            if t.id == chunk_id:
                return t
        raise KeyError(f"no chunk {chunk_id} in the task graph (ids: {[t.id for t in self.tasks]})")

    def graph(self) -> nx.DiGraph:
        """The rests-on DAG (nodes: chunk ids with the task as attribute ``task``)."""
        g = nx.DiGraph()
        for t in self.tasks:
            g.add_node(t.id, task=t)
        g.add_edges_from(self.edges)
        return g

    def to_json(self) -> dict:
        """The ``schedule.json`` document."""
        seq = {s.chunk_id: s for s in self.sequential.slots}
        chunks = []
        for t, s in zip(self.tasks, self.schedule.slots):
            chunks.append({
                "id": t.id, "uav": s.uav, "start_s": s.start_s, "end_s": s.end_s,
                "depends_on": list(t.depends_on), "depart_s": s.depart_s, "return_s": s.return_s,
                "order": t.order, "volume_m3": t.volume_m3, "material_m3": t.material_m3, "print_s": t.print_s,
                "transit_s": list(t.transit_s), "ground": t.ground,
                "extent": {"lo": list(t.extent_lo), "hi": list(t.extent_hi)}, "approach": list(t.approach),
                "sequential": seq[t.id].to_json(),
            })
        return {
            "mode": self.mode,
            "makespan_s": self.makespan_s,
            "sequential_makespan_s": self.sequential_makespan_s,
            "lower_bound_s": self.lower_bound_s,
            "speedup": self.sequential_makespan_s / self.makespan_s if self.makespan_s > 0 else 1.0,
            "lower_bound": self.bound.to_json(),
            "separation": self.separation.to_json(),
            "durations": self.durations,
            "evaluations": self.evaluations,
            "n_uavs": self.n_uavs,
            "capacities_m3": list(self.capacities_m3),
            "pads": [list(p) for p in self.pads],
            "edges": [list(e) for e in self.edges],
            "conflicts": [list(c) for c in self.conflicts],
            "chunks": chunks,
        }

    @classmethod
    def from_json(cls, d: dict) -> "TaskGraph":
        tasks, slots, seq = [], [], []
        for c in d["chunks"]:
            tasks.append(ChunkTask(
                id=int(c["id"]), order=int(c["order"]), volume_m3=float(c["volume_m3"]),
                material_m3=float(c["material_m3"]), print_s=float(c["print_s"]),
                transit_s=tuple(map(float, c["transit_s"])), depends_on=tuple(map(int, c["depends_on"])),
                ground=bool(c["ground"]), extent_lo=_vec(c["extent"]["lo"]), extent_hi=_vec(c["extent"]["hi"]),
                approach=_vec(c["approach"]),
            ))
            slots.append(Slot(int(c["id"]), int(c["uav"]), float(c["depart_s"]), float(c["start_s"]),
                              float(c["end_s"]), float(c["return_s"])))
            q = c["sequential"]
            seq.append(Slot(int(c["id"]), int(q["uav"]), float(q["depart_s"]), float(q["start_s"]),
                            float(q["end_s"]), float(q["return_s"])))
        lb, sep = d["lower_bound"], d["separation"]
        return cls(
            tasks=tuple(tasks),
            edges=tuple((int(a), int(b)) for a, b in d["edges"]),
            conflicts=tuple((int(a), int(b)) for a, b in d["conflicts"]),
            schedule=Schedule(str(d["mode"]), tuple(slots)),
            sequential=Schedule("sequential", tuple(seq)),
            bound=LowerBound(float(lb["critical_path_s"]), float(lb["work_per_uav_s"]),
                             float(lb["conflict_clique_s"]), float(lb.get("concurrency_s", 0.0)),
                             float(lb.get("fractional_s", 0.0))),
            separation=Separation(float(sep["half_span_m"]), float(sep["arm_reach_m"]), float(sep["margin_m"])),
            capacities_m3=tuple(map(float, d["capacities_m3"])),
            pads=tuple(_vec(p) for p in d["pads"]),
            durations=str(d.get("durations", "estimate")),
            evaluations=int(d.get("evaluations", 0)),
        )

    def save(self, path: str | Path) -> Path:
        """Write ``schedule.json``."""
        path = Path(path)
        path.write_text(json.dumps(self.to_json(), indent=2) + "\n")
        return path

    @classmethod
    def load(cls, path: str | Path) -> "TaskGraph":
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"schedule file not found: {path}")
        return cls.from_json(json.loads(path.read_text()))


def _vec(v: list) -> Vec3:
    if len(v) != 3:
        raise ValueError(f"expected a 3-vector, got {v!r}")
    return (float(v[0]), float(v[1]), float(v[2]))
