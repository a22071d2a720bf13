"""``aerial-print fly`` on a one-chunk plan: slices when needed, writes track.json and pictures."""

import json

import pytest
import trimesh

from aerial_print_env.cli.main import main
from aerial_print_env.geometry.plan import BSPNode, Chunk, ChunkPlan
from aerial_print_env.geometry.plan_io import save_plan


@pytest.fixture()
def plan_dir(tmp_path):
    box = trimesh.creation.box((0.08, 0.08, 0.012))
    box.apply_translation((0.0, 0.0, 0.006))
    chunk = Chunk(id=0, mesh=box, volume_m3=float(box.volume), order=0, uav=0)
    plan = ChunkPlan(chunks=(chunk,), tree=BSPNode(chunk_id=0), feasible=True, cost=0.0, cv=0.0,
                     mesh_volume_m3=float(box.volume), capacities_m3=(4e-3,), phi_max=0.7)
    save_plan(plan, tmp_path)
    return tmp_path


def test_fly_writes_figures_and_pictures(plan_dir, capsys):
    out = plan_dir / "fly"
    rc = main(["fly", str(plan_dir), "--chunk", "0", "--layers", "0:1", "--speed", "0.1", "--out", str(out),
               "--quiet"])
    assert rc == 0
    assert (plan_dir / "gcode" / "chunk_0.gcode").is_file()  # sliced first, and kept
    data = json.loads((out / "track.json").read_text())
    for key in ("rms_mm", "p95_mm", "max_mm", "sim_seconds", "wall_seconds", "realtime_factor"):
        assert key in data and data[key] >= 0
    assert data["rms_mm"] < 3.0 and data["layers"] == 1
    assert (out / "track.png").stat().st_size > 10_000 and (out / "error.png").stat().st_size > 10_000
    assert "read" not in capsys.readouterr().out.splitlines()[0]
    rc = main(["fly", str(plan_dir), "--chunk", "0", "--layers", "0:1", "--arm", "passive", "--out", str(out),
               "--quiet"])
    assert rc == 0 and json.loads((out / "track.json").read_text())["arm_mode"] == "passive"
    assert capsys.readouterr().out.startswith("read ")  # the G-code written the first time


def test_fly_bad_arguments(plan_dir, capsys):
    assert main(["fly", str(plan_dir), "--chunk", "7"]) == 2
    assert "no chunk with id 7" in capsys.readouterr().err
    assert main(["fly", str(plan_dir), "--chunk", "0", "--speed", "-1"]) == 2
    assert "speed" in capsys.readouterr().err
    assert main(["fly", str(plan_dir), "--chunk", "0", "--layers", "50:60"]) == 2
