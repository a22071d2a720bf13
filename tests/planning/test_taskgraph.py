"""schedule.json: the required keys, and a lossless round trip."""

from __future__ import annotations

import json

from aerial_print_env.config import load_config
from aerial_print_env.planning import TaskGraph, build_task_graph

from .conftest import tower_grid


def _tg() -> TaskGraph:
    return build_task_graph(tower_grid(2, 2, 2, spacing=2.0),
                            load_config(overrides={"fleet": {"count": 3, "capacity_l": [6.0]}}))


def test_schedule_json_has_the_documented_keys() -> None:
    d = _tg().to_json()
    for key in ("makespan_s", "sequential_makespan_s", "lower_bound_s", "chunks", "edges", "separation"):
        assert key in d
    for c in d["chunks"]:
        assert {"id", "uav", "start_s", "end_s", "depends_on"} <= set(c)
    assert [c["depends_on"] for c in d["chunks"]][4:] == [[0], [1], [2], [3]]
    json.dumps(d)


def test_round_trip(tmp_path) -> None:
    tg = _tg()
    path = tg.save(tmp_path / "schedule.json")
    back = TaskGraph.load(path)
    assert back == tg
    assert back.to_json() == tg.to_json()
    assert set(back.graph().edges) == set(tg.edges)
