"""slicer.mode auto: layers normal to a chosen direction, the tool axis along it, the choice in the G-code and plan."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import trimesh

from aerial_print_env.cli.main import main
from aerial_print_env.config.slicer import SlicerConfig
from aerial_print_env.geometry.overhang import choose_build
from aerial_print_env.geometry.plan import BSPNode, Chunk, ChunkPlan
from aerial_print_env.geometry.plan_io import load_plan, save_plan
from aerial_print_env.slicing import read_gcode, slice_plan
from aerial_print_env.slicing.errors import SlicerError
from aerial_print_env.slicing.layers import layer_frame, slice_layers
from aerial_print_env.slicing.slicer import slice_chunk

AUTO = SlicerConfig(mode="auto")


@pytest.fixture
def wedge_chunk() -> Chunk:
    """A prism on the ground whose +x side leans 60 degrees out from vertical (0.10 m high, 0.15 m deep)."""
    xz = [(0.0, 0.0), (0.10, 0.0), (0.10 + 0.10 * math.tan(math.radians(60)), 0.10), (0.0, 0.10)]
    mesh = trimesh.convex.convex_hull(np.array([(x, y, z) for x, z in xz for y in (0.0, 0.15)]))
    return Chunk(id=0, mesh=mesh, volume_m3=float(mesh.volume), order=0)


def test_auto_slices_along_the_chosen_direction(wedge_chunk: Chunk) -> None:
    build = choose_build(wedge_chunk, AUTO)
    d = np.array(build.chosen.direction)
    assert build.chosen.overhang_m2 == 0.0 and d[0] > 0.2
    tp = slice_chunk(wedge_chunk, replace_infill(AUTO, 1.0))
    assert np.allclose(tp.tool_axis, d, atol=0)
    heights = tp.end[tp.extruding] @ d - (wedge_chunk.mesh.vertices @ d).min()  # nozzle on layer planes normal to d
    stack = slice_layers(wedge_chunk, "auto", AUTO.layer_height, AUTO.first_layer_height, d)
    assert np.abs(heights[:, None] - stack.tops[None, :]).min(axis=1).max() < 1e-9
    assert tp.total_volume == pytest.approx(wedge_chunk.mesh.volume, rel=0.03)
    pts = np.concatenate([tp.start[tp.extruding], tp.end[tp.extruding]])
    pts = pts[np.random.default_rng(0).choice(len(pts), size=min(len(pts), 1500), replace=False)]
    assert trimesh.proximity.signed_distance(wedge_chunk.mesh, pts).min() >= -AUTO.bead_width / 2 - 1e-9


def replace_infill(cfg: SlicerConfig, density: float) -> SlicerConfig:
    from dataclasses import replace

    return replace(cfg, infill_density=density)


@pytest.mark.parametrize("name, fixed", [("box_chunk", "planar"), ("tilted_chunk", None)])
def test_auto_on_a_fixed_modes_direction_gives_that_modes_toolpath(name: str, fixed: str | None, request) -> None:
    chunk: Chunk = request.getfixturevalue(name)
    build = choose_build(chunk, AUTO)
    if fixed is not None:
        assert build.chosen.name == fixed
    mode = build.chosen.name if build.chosen.name in ("planar", "base-parallel") else None
    if mode is None:
        pytest.skip(f"auto chose {build.chosen.name} for {name}")
    a, b = slice_chunk(chunk, AUTO), slice_chunk(chunk, SlicerConfig(mode=mode))
    for f in ("start", "end", "volume", "feed", "layer", "kind", "tool_axis"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f


def test_fixed_modes_ignore_a_direction(tilted_chunk: Chunk) -> None:
    a = slice_chunk(tilted_chunk, SlicerConfig(mode="base-parallel"), direction=np.array([1.0, 0.0, 1.0]))
    b = slice_chunk(tilted_chunk, SlicerConfig(mode="base-parallel"))
    assert np.array_equal(a.end, b.end) and np.array_equal(a.tool_axis, b.tool_axis)


def test_layer_frame_of_any_direction(box_chunk: Chunk) -> None:
    d = np.array([0.3, -0.2, 0.9])
    frame = layer_frame(box_chunk, "auto", d)
    assert np.allclose(frame.axis, d / np.linalg.norm(d))
    assert np.allclose(frame.rotation @ frame.rotation.T, np.eye(3))
    assert np.linalg.det(frame.rotation) == pytest.approx(1.0)
    assert frame.to_local(box_chunk.mesh.vertices)[:, 2].min() == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(SlicerError, match="auto"):
        layer_frame(box_chunk, "auto")
    with pytest.raises(SlicerError, match="build direction"):
        layer_frame(box_chunk, "auto", np.zeros(3))


@pytest.fixture
def wedge_plan(wedge_chunk: Chunk, box_chunk: Chunk) -> ChunkPlan:
    box = Chunk(id=1, mesh=box_chunk.mesh.copy(), volume_m3=box_chunk.volume_m3, order=1, uav=1)
    box.mesh.apply_translation((0.5, 0.0, 0.0))
    tree = BSPNode(chunk_id=0)
    return ChunkPlan(chunks=(wedge_chunk, box), tree=tree, feasible=True, cost=0.0, cv=0.0,
                     mesh_volume_m3=wedge_chunk.volume_m3 + box.volume_m3, capacities_m3=(0.004, 0.004),
                     phi_max=math.radians(45))


def test_slice_plan_writes_the_choice_into_header_summary_and_plan(tmp_path, wedge_plan: ChunkPlan) -> None:
    save_plan(wedge_plan, tmp_path)
    slice_plan(wedge_plan, AUTO, tmp_path, preview=False, progress=False)
    text = (tmp_path / "gcode" / "chunk_0.gcode").read_text()
    head = text[:6000]
    assert "; build: tilt 45.0 az 0 (mode auto)" in head
    assert "; unsupported overhang [m^2]: 0.000000" in head
    assert "; candidate planar: 0.0000,0.0000,1.0000: overhang 0.030000 m^2" in head
    assert "; overhang limit [deg]: 45" in head
    tp = read_gcode(tmp_path / "gcode" / "chunk_0.gcode")
    t = math.radians(45.0)  # the plan's phi_max, the outer cone
    assert np.allclose(tp.tool_axis, [math.sin(t), 0.0, math.cos(t)], atol=1e-12)
    box_text = (tmp_path / "gcode" / "chunk_1.gcode").read_text()
    assert "; build: planar (mode auto)" in box_text[:6000] and "\n;TOOL_AXIS:" not in box_text
    summary = json.loads((tmp_path / "gcode" / "summary.json").read_text())
    assert summary["chunks"][0]["build"] == "tilt 45.0 az 0" and summary["chunks"][0]["overhang_m2"] == 0.0
    plan = load_plan(tmp_path)
    assert plan.chunks[0].build.mode == "auto" and plan.chunks[0].build.chosen.name == "tilt 45.0 az 0"
    assert plan.chunks[0].build.candidate("planar").overhang_m2 == pytest.approx(0.1 / 0.5 * 0.15, rel=1e-6)


def test_slice_plan_planar_reports_the_overhang(tmp_path, wedge_plan: ChunkPlan) -> None:
    slice_plan(wedge_plan, SlicerConfig(), tmp_path, preview=False, progress=False)
    head = (tmp_path / "gcode" / "chunk_0.gcode").read_text()[:6000]
    assert "; build: planar (mode planar)" in head and "; unsupported overhang [m^2]: 0.030000" in head
    assert not (tmp_path / "plan.json").exists()  # only an existing plan.json is updated


def test_cli_slice_auto_prints_the_overhang(tmp_path, wedge_plan: ChunkPlan, capsys) -> None:
    save_plan(wedge_plan, tmp_path)
    assert main(["slice", str(tmp_path), "--quiet", "--no-preview", "--mode", "auto"]) == 0
    out = capsys.readouterr().out
    assert "overhang [cm2]" in out and "tilt 45.0 az 0" in out and "unsupported overhang in all: 0.00 cm^2" in out
    assert main(["slice", str(tmp_path), "--quiet", "--no-preview", "--mode", "planar"]) == 0
    assert "unsupported overhang in all: 300.00 cm^2" in capsys.readouterr().out
    assert load_plan(tmp_path).chunks[0].build.mode == "planar"
