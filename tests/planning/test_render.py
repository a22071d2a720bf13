"""The task-graph and Gantt pictures are written as PNGs."""

from __future__ import annotations

from aerial_print_env.config import load_config
from aerial_print_env.planning import build_task_graph
from aerial_print_env.planning.render import render_gantt, render_taskgraph

from .conftest import tower_grid


def test_pictures_are_written(tmp_path) -> None:
    tg = build_task_graph(tower_grid(2, 2, 3, spacing=2.0),
                          load_config(overrides={"fleet": {"count": 4, "capacity_l": [8.0]}}))
    for fn, name in ((render_taskgraph, "taskgraph.png"), (render_gantt, "gantt.png")):
        path = fn(tg, tmp_path / name)
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert path.stat().st_size > 5000
