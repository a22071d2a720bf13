"""The evaluation's results: episodes per controller and scenario, summarised over seeds.

A :class:`Results` collects one record per (controller, scenario, seed) as episodes finish, so
that an interrupted evaluation can still write what it has; :meth:`Results.to_json` gives the
``results.json`` layout and :meth:`Results.from_json` reads it back.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from .metrics import METRIC_KEYS, METRICS, relative_change, summarize


def _number(value: Any) -> float:
    """A metric's value as a float: NaN for None (results.json writes NaN as null)."""
    return math.nan if value is None else float(value)


@dataclass
class Cell:
    """The episodes of one controller in one scenario."""

    controller: str
    scenario: str
    episodes: list[dict[str, float]] = field(default_factory=list)
    seeds: list[int] = field(default_factory=list)

    def add(self, seed: int, record: Mapping[str, float]) -> None:
        if seed in self.seeds:
            raise ValueError(f"seed {seed} already evaluated for {self.controller!r} in {self.scenario!r}")
        at = bisect.bisect(self.seeds, int(seed))
        self.seeds.insert(at, int(seed))
        self.episodes.insert(at, {m.key: _number(record[m.key]) if m.key in record or not m.optional else math.nan
                                  for m in METRICS})

    def summary(self) -> dict[str, dict[str, float]]:
        return summarize(self.episodes)


@dataclass
class Results:
    """Every evaluated cell, in the order first seen, plus free-form metadata (command, versions)."""

    meta: dict[str, Any] = field(default_factory=dict)
    cells: dict[tuple[str, str], Cell] = field(default_factory=dict)

    def declare(self, controller: str, scenario: str) -> None:
        """Fix the table order of a cell before its episodes arrive (in any order)."""
        if (controller, scenario) not in self.cells:
            self.cells[(controller, scenario)] = Cell(controller, scenario)

    def add(self, controller: str, scenario: str, seed: int, record: Mapping[str, float]) -> None:
        """Record one finished episode (seeds are kept sorted within a cell)."""
        self.declare(controller, scenario)
        self.cells[(controller, scenario)].add(seed, record)

    def filled(self) -> list[Cell]:
        """The cells that hold at least one episode, in table order."""
        return [c for c in self.cells.values() if c.episodes]

    @property
    def controllers(self) -> list[str]:
        return list(dict.fromkeys(c.controller for c in self.filled()))

    @property
    def scenarios(self) -> list[str]:
        return list(dict.fromkeys(c.scenario for c in self.filled()))

    def mean(self, controller: str, scenario: str, metric: str) -> float:
        cell = self.cells.get((controller, scenario))
        if cell is None or not cell.episodes:
            return math.nan
        return cell.summary()[metric]["mean"]

    def change_vs(self, reference: str, controller: str, scenario: str, metric: str) -> float:
        """Relative change of ``metric``'s mean against the reference controller on the same seeds."""
        ref = self.cells.get((reference, scenario))
        cand = self.cells.get((controller, scenario))
        if ref is None or cand is None or not ref.episodes or not cand.episodes:
            return math.nan
        common = sorted(set(ref.seeds) & set(cand.seeds))
        if not common:
            return math.nan
        pick = lambda cell: [cell.episodes[cell.seeds.index(s)] for s in common]  # noqa: E731
        return relative_change(summarize(pick(cand))[metric]["mean"], summarize(pick(ref))[metric]["mean"])

    def to_json(self) -> dict[str, Any]:
        return {
            "meta": self.meta,
            "metrics": list(METRIC_KEYS),
            "results": [
                {
                    "controller": cell.controller,
                    "scenario": cell.scenario,
                    "seeds": list(cell.seeds),
                    "summary": cell.summary(),
                    "episodes": [{"seed": s, **e} for s, e in zip(cell.seeds, cell.episodes)],
                }
                for cell in self.filled()
            ],
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "Results":
        if "results" not in data:
            raise ValueError("not a results.json: no 'results' key")
        out = cls(meta=dict(data.get("meta", {})))
        for entry in data["results"]:
            for ep in entry["episodes"]:
                out.add(entry["controller"], entry["scenario"], int(ep["seed"]), ep)
        return out
