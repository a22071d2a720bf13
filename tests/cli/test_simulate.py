"""``aerial-print simulate`` on the tiny two-chunk plan: its files and their contents."""

from __future__ import annotations

import json

import pytest
import yaml

from aerial_print_env.cli.main import main
from aerial_print_env.envs.small_world import SMALL_OVERRIDES, stacked_plan
from aerial_print_env.geometry import save_plan
from aerial_print_env.sim.deposition import read_beads_ply


@pytest.fixture(scope="module")
def plan_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("plan")
    save_plan(stacked_plan(), root)
    cfg = root / "small.yaml"
    cfg.write_text(yaml.safe_dump({**SMALL_OVERRIDES, "env": {"cache_dir": str(root / "cache")}}))
    return root, cfg


@pytest.mark.slow
def test_simulate_writes_metrics_beads_and_picture(plan_dir) -> None:
    root, cfg = plan_dir
    out = root / "out"
    assert main(["simulate", str(root), "--config", str(cfg), "--out", str(out), "--quiet"]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["scenario"] == "nominal" and not doc["interrupted"]
    assert doc["whole"]["chunks_done"] == 2 and doc["crashes"] == []
    assert set(doc["chunks"]) == {"0", "1"}
    beads = read_beads_ply(out / "beads.ply")
    assert len(beads["volume"]) == doc["whole"]["beads"]
    assert (out / "final.png").stat().st_size > 1000


def test_simulate_stops_early_and_keeps_what_it_has(plan_dir) -> None:
    root, cfg = plan_dir
    out = root / "short"
    assert main(["simulate", str(root), "--config", str(cfg), "--out", str(out), "--quiet",
                 "--scenario", "disturbed", "--max-seconds", "3"]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["scenario"] == "disturbed" and doc["sim_seconds"] == pytest.approx(3.0, abs=0.05)


def test_bad_arguments(plan_dir, tmp_path, capsys) -> None:
    root, cfg = plan_dir
    assert main(["simulate", str(tmp_path)]) == 2
    assert "no plan.json" in capsys.readouterr().err
    assert main(["simulate", str(root), "--scenario", "stormy"]) == 2
    assert "unknown scenario" in capsys.readouterr().err


@pytest.mark.parametrize("mode", ["base-parallel", "auto"])
def test_simulate_flies_base_parallel_and_auto_plans_with_the_actuated_arm(plan_dir, tmp_path, mode) -> None:
    root, _ = plan_dir
    cfg = tmp_path / "actuated.yaml"
    over = {**SMALL_OVERRIDES, "env": {"cache_dir": str(tmp_path / "cache")}}
    over["fleet"] = {**over.get("fleet", {}), "arm": {"mode": "actuated"}}
    over["slicer"] = {**over.get("slicer", {}), "mode": mode}
    cfg.write_text(yaml.safe_dump(over))
    out = tmp_path / "out"
    assert main(["simulate", str(root), "--config", str(cfg), "--out", str(out), "--quiet",
                 "--max-seconds", "25"]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["crashes"] == [] and doc["whole"]["beads"] > 0
    assert 0 <= doc["whole"]["tool_axis_rms_deg"] < 2.0


def test_simulate_uses_the_settings_the_plan_was_made_with(plan_dir, tmp_path, capsys) -> None:
    """A plan folder's config.yaml (written by chunk and plan) is simulate's default config."""
    from aerial_print_env.config import PLAN_CONFIG, load_config, save_config

    root, cfg = plan_dir
    folder = tmp_path / "plan"
    save_plan(stacked_plan(), folder)
    save_config(load_config(cfg), folder / PLAN_CONFIG)
    assert load_config(folder / PLAN_CONFIG) == load_config(cfg)  # the YAML reads back to the same settings
    out = tmp_path / "out"
    assert main(["simulate", str(folder), "--out", str(out), "--max-seconds", "2"]) == 0
    assert "using the plan's settings" in capsys.readouterr().out
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["sim_seconds"] == pytest.approx(2.0, abs=0.05) and doc["crashes"] == []
