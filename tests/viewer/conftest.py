"""A small run folder for the viewer tests: the tiny two-chunk plan, sliced and scheduled, and a
short fleet print of it (``aerial-print simulate --max-seconds``)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from aerial_print_env.cli.main import main
from aerial_print_env.config import load_config
from aerial_print_env.envs.small_world import SMALL_OVERRIDES, stacked_plan
from aerial_print_env.geometry import save_plan

PRINT_SECONDS = 30.0


def make_run(root: Path, seconds: float = PRINT_SECONDS) -> Path:
    """plan.json, gcode/, schedule.json in ``root`` and the fleet print in ``root/sim``; returns ``root``."""
    from aerial_print_env.planning import build_task_graph
    from aerial_print_env.slicing import read_gcode, slice_plan

    plan = stacked_plan()
    save_plan(plan, root)
    cfg_file = root / "small.yaml"
    cfg_file.write_text(yaml.safe_dump({**SMALL_OVERRIDES, "env": {"cache_dir": str(root / "cache")}}))
    cfg = load_config(cfg_file)
    files = slice_plan(plan, cfg.slicer, root, preview=False, progress=False)
    tg = build_task_graph(plan, cfg, {cid: read_gcode(p) for cid, p in files.items()}, progress=False)
    tg.save(root / "schedule.json")
    assert main(["simulate", str(root), "--config", str(cfg_file), "--out", str(root / "sim"), "--quiet",
                 "--max-seconds", str(seconds)]) == 0
    return root


@pytest.fixture(scope="session")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_run(tmp_path_factory.mktemp("viewer_run"))
