"""Reading run folders for the viewer, building the scene without a browser, and ``aerial-print view``'s
errors (a folder with nothing to show, a truncated beads.ply, a port in use) and export."""

from __future__ import annotations

import shutil
import socket

import numpy as np
import pytest

from aerial_print_env.cli.main import main
from aerial_print_env.viewer.run import ViewerInputError, load_run


def test_finds_plan_print_and_demo_layouts(run_dir, tmp_path) -> None:
    run = load_run(run_dir / "sim")  # a fleet print: its plan is the folder above
    assert run.plan_dir == run_dir and set(run.chunks) == {0, 1} and set(run.toolpaths) == {0, 1}
    assert run.schedule is not None and run.poses is not None and run.beads is not None
    assert len(run.planes) == 1  # the one cut between the two stacked chunks
    assert np.all(np.diff(run.beads["time"]) >= 0)
    states = run.chunk_state(0.0)
    assert states == {0: "waiting", 1: "waiting"}
    assert run.chunk_state(run.end_time)[0] == "done"
    plan_only = load_run(run_dir)  # the plan folder: chunks, toolpaths, schedule, and its first print
    assert plan_only.print_dir == run_dir / "sim"
    demo = tmp_path / "demo"  # the demo's layout: plan/ and print_<controller>/
    shutil.copytree(run_dir, demo / "plan", ignore=shutil.ignore_patterns("sim", "cache"))
    shutil.copytree(run_dir / "sim", demo / "print_se3")
    run = load_run(demo)
    assert run.plan_dir == demo / "plan" and run.print_dir == demo / "print_se3"
    with pytest.raises(ViewerInputError, match="no fleet print 'print_x'"):
        load_run(demo, "print_x")


def test_scene_graph_and_time(run_dir) -> None:
    from aerial_print_env.viewer.app import open_view

    server, view = open_view(load_run(run_dir / "sim"), port=0)
    try:
        assert view.beads is not None and view.fleet is not None and view.fleet.n == 2
        view.set_time(0.0)
        assert not view.beads.current.visible and not any(b.visible for b in view.beads.bins)
        end = view.slider.max
        view.set_time(end)
        assert view.beads.shown == len(view.run.beads["time"])
        b = view.run.beads["centre"][0]
        i = view.beads.pick(b + np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -1.0]), end, 0.01)
        assert i is not None and "chunk" in view.describe(i) and "deviation" in view.describe(i)
        view._set_bead_mode("chunk")
        assert view.beads.mode == "chunk" and not view.bar.visible
    finally:
        server.stop()


def test_nothing_to_show(tmp_path, capsys) -> None:
    (tmp_path / "notes.txt").write_text("hello")
    assert main(["view", str(tmp_path), "--seconds", "0.1"]) == 2
    err = capsys.readouterr().err
    assert "nothing to show" in err and "plan.json" in err and "Traceback" not in err
    assert main(["view", str(tmp_path / "missing")]) == 2
    assert "is not a folder" in capsys.readouterr().err


def test_truncated_beads(run_dir, tmp_path, capsys) -> None:
    bad = tmp_path / "sim"
    shutil.copytree(run_dir / "sim", bad)
    data = (bad / "beads.ply").read_bytes()
    (bad / "beads.ply").write_bytes(data[: len(data) - 40])
    assert main(["view", str(bad), "--seconds", "0.1"]) == 2
    err = capsys.readouterr().err
    assert "truncated" in err and "beads.ply" in err and "Traceback" not in err


def test_port_in_use(run_dir, capsys) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        assert main(["view", str(run_dir / "sim"), "--port", str(port), "--seconds", "0.1"]) == 2
    err = capsys.readouterr().err
    assert f"port {port} on 127.0.0.1 is already in use" in err and "--port" in err and "Traceback" not in err


def test_serves_and_exports(run_dir, tmp_path, capsys) -> None:
    assert main(["view", str(run_dir / "sim"), "--port", "0", "--seconds", "0.2"]) == 0
    assert "viewer at http://127.0.0.1:" in capsys.readouterr().out
    page = tmp_path / "print.html"
    assert main(["view", str(run_dir / "sim"), "--export", str(page)]) == 0
    text = page.read_text()
    assert "__VISER_EMBED_DATA__" in text and len(text) > 100_000
    assert main(["view", str(run_dir / "sim"), "--export", str(tmp_path / "print.viser")]) == 0
    assert (tmp_path / "print.viser").stat().st_size > 1000
    assert main(["view", str(run_dir / "sim"), "--export", str(tmp_path / "print.png")]) == 2
