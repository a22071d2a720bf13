"""``aerial-print plan``: chunker outputs plus schedule.json, taskgraph.png and gantt.png."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from aerial_print_env.cli.main import main
from aerial_print_env.config import load_config
from aerial_print_env.geometry import save_plan
from aerial_print_env.planning import TaskGraph, violations
from tests.baselines.scripts import load_script

from .planning.conftest import tower_grid


def _check_outputs(out: Path) -> dict:
    doc = json.loads((out / "schedule.json").read_text())
    for key in ("makespan_s", "sequential_makespan_s", "lower_bound_s"):
        assert doc[key] > 0
    assert doc["lower_bound_s"] <= doc["makespan_s"] + 1e-6 <= doc["sequential_makespan_s"] + 2e-6
    for c in doc["chunks"]:
        assert {"id", "uav", "start_s", "end_s", "depends_on"} <= set(c)
    assert violations(TaskGraph.from_json(doc)) == []
    for png in ("taskgraph.png", "gantt.png"):
        assert (out / png).read_bytes()[:4] == b"\x89PNG"
    return doc


@pytest.mark.slow
def test_plan_chunks_and_schedules_a_builtin(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    assert main(["plan", "--builtin", "box", "--fleet", "4x8", "--out", str(out), "--quiet"]) == 0
    for name in ("plan.json", "chunks.png", "tree.png"):  # the chunker's own outputs
        assert (out / name).exists()
    doc = _check_outputs(out)
    assert len(doc["chunks"]) == len(json.loads((out / "plan.json").read_text())["chunks"])
    assert "makespan" in capsys.readouterr().out


def test_plan_schedules_an_existing_plan(tmp_path, capsys) -> None:
    plan_dir = tmp_path / "plan"
    save_plan(tower_grid(2, 2, 2, spacing=2.0), plan_dir)
    out = tmp_path / "sched"
    assert main(["plan", "--plan", str(plan_dir), "--fleet", "4x6", "--out", str(out), "--mode", "sequential"]) == 0
    doc = _check_outputs(out)
    assert doc["mode"] == "sequential"
    assert doc["makespan_s"] == pytest.approx(doc["sequential_makespan_s"])
    assert [c["depends_on"] for c in doc["chunks"]] == [[], [], [], [], [0], [1], [2], [3]]


def test_plan_reports_a_fleet_too_small(tmp_path, capsys) -> None:
    plan_dir = tmp_path / "plan"
    save_plan(tower_grid(2, 2, 2, spacing=2.0), plan_dir)
    assert main(["plan", "--plan", str(plan_dir), "--fleet", "1x3", "--out", str(tmp_path / "o")]) == 2
    assert "cannot be shared" in capsys.readouterr().err


@pytest.mark.slow
def test_plan_with_slice_uses_gcode_times(tmp_path, capsys) -> None:
    plan_dir = tmp_path / "plan"
    save_plan(tower_grid(2, 1, 2, spacing=2.0), plan_dir)
    out = tmp_path / "sliced"
    assert main(["plan", "--plan", str(plan_dir), "--fleet", "4x4", "--out", str(out), "--slice", "--quiet",
                 "--no-pictures"]) == 0
    doc = json.loads((out / "schedule.json").read_text())
    assert doc["durations"] == "toolpath"
    assert sorted(p.name for p in (out / "gcode").glob("chunk_*.gcode")) == [f"chunk_{i}.gcode" for i in range(4)]
    estimate = 2e-3 / (0.010 * 0.006 * 0.1)  # 2 L at the default bead section and speed
    assert all(c["print_s"] > 0.9 * estimate for c in doc["chunks"])  # walls, infill and travel at G-code feeds
    # the rotor clearance is reported: these short towers rise less than the rotors' height anywhere
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("rotor clearance"))
    assert "0 chunk pairs" in line and "the schedule prints the blocker first in 0" in line


@pytest.mark.skipif(importlib.util.find_spec("pymeshfix") is None, reason="pymeshfix not installed")
def test_plan_repair_closes_small_holes(tmp_path, capsys) -> None:
    from .geometry.test_repair import holed_sphere

    path = tmp_path / "holes.stl"
    holed_sphere()[1].export(path)
    out = tmp_path / "run"
    args = ["plan", "--mesh", str(path), "--fleet", "1x5", "--out", str(out), "--quiet", "--no-pictures"]
    assert main(args) == 2
    assert "29 open or non-manifold edges" in capsys.readouterr().err
    assert main([*args, "--repair"]) == 0
    assert "filled 3 holes" in capsys.readouterr().out
    assert json.loads((out / "schedule.json").read_text())["makespan_s"] > 0


SMALL_CONFIG = """\
mesh: box
fleet:
  count: 4
  capacity_l: [7]
search:
  max_rounds: 20
schedule:
  search_evaluations: 20
  priority_passes: 5
  order_evaluations: 20
  order_restarts: 2
"""


def test_benchmark_reports_the_cli_figures(tmp_path, capsys) -> None:
    """The schedule benchmark runs ``aerial-print plan --config FILE --slice``'s own code path: on the
    same config it reports the makespans and bound the CLI writes, from the same schedule."""
    config = tmp_path / "small.yaml"
    config.write_text(SMALL_CONFIG)
    out = tmp_path / "cli"
    assert main(["plan", "--config", str(config), "--slice", "--out", str(out), "--quiet", "--no-pictures"]) == 0
    doc = json.loads((out / "schedule.json").read_text())
    assert doc["durations"] == "toolpath"
    bench = load_script("bench_schedule", "benchmarks")
    [row] = bench.run("small", config, load_config(config), [("as configured", {})], out=tmp_path / "bench")
    assert row["par_h"] * 3600 == pytest.approx(doc["makespan_s"], rel=1e-12)
    assert row["seq_h"] * 3600 == pytest.approx(doc["sequential_makespan_s"], rel=1e-12)
    assert row["lb_h"] * 3600 == pytest.approx(doc["lower_bound_s"], rel=1e-12)
    bench_doc = json.loads((tmp_path / "bench" / "small" / "schedule.json").read_text())
    assert [(c["id"], c["uav"], c["start_s"]) for c in bench_doc["chunks"]] == \
        [(c["id"], c["uav"], c["start_s"]) for c in doc["chunks"]]
