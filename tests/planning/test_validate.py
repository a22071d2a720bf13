"""The schedule checker finds each kind of broken promise."""

from __future__ import annotations

from dataclasses import replace

from aerial_print_env.config import load_config
from aerial_print_env.planning import TaskGraph, build_task_graph, violations

from .conftest import block_row, slab_stack


def _shift(tg: TaskGraph, chunk_id: int, dt: float) -> TaskGraph:
    slots = tuple(replace(s, depart_s=s.depart_s + dt, start_s=s.start_s + dt, end_s=s.end_s + dt,
                          return_s=s.return_s + dt) if s.chunk_id == chunk_id else s for s in tg.schedule.slots)
    return replace(tg, schedule=replace(tg.schedule, slots=slots))


def test_valid_schedule_has_no_violations() -> None:
    tg = build_task_graph(slab_stack(3))
    assert violations(tg) == []


def test_dependency_and_conflict_violations_are_found() -> None:
    tg = build_task_graph(slab_stack(2))
    early = _shift(tg, 1, -(tg.end_s[0] - tg.start_s[0]) / 2)
    found = violations(early)
    assert any("before chunk 0, which it rests on" in v for v in found)
    assert any("printed at the same time" in v for v in found)


def test_uav_and_material_violations_are_found() -> None:
    cfg = load_config(overrides={"fleet": {"count": 2, "capacity_l": [1.0]}})
    tg = build_task_graph(block_row(2), cfg)  # two 1 L blocks, one per UAV
    slots = tuple(replace(s, uav=0) for s in tg.schedule.slots)
    both_on_zero = replace(tg, schedule=replace(tg.schedule, slots=slots))
    found = violations(both_on_zero)
    assert any("UAV 0 prints 2 L but carries 1 L" in v for v in found)
