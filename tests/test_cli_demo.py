"""The end-to-end demo, quick: every stage runs and the report links what it made."""

import json
import subprocess
import sys

import pytest

from aerial_print_env.cli.main import build_parser


def test_demo_parser_defaults():
    args = build_parser().parse_args(["demo", "--quick", "--set", "slicer.layer_height=0.02"])
    assert args.quick and args.quick_seconds == 90.0 and args.scenario == "disturbed"
    assert args.overrides == ["slicer.layer_height=0.02"]



@pytest.mark.slow
def test_quick_demo_writes_the_report(tmp_path):
    # its own process: the demo renders offscreen (EGL), which must not share a process with other tests' contexts
    cmd = [sys.executable, "-m", "aerial_print_env.cli.main", "demo", "--quick", "--quick-seconds", "60",
           "--out", str(tmp_path), "--quiet", "--set", "slicer.layer_height=0.03",
           "--set", "slicer.first_layer_height=0.03"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1500)
    assert proc.returncode == 0, proc.stderr[-3000:]
    text = (tmp_path / "report.md").read_text()
    for name in ("chunks.png", "gantt.png", "final.png", "tracking.png", "results.md", "rms.png"):
        assert (tmp_path / name).is_file(), name
    assert "![Decomposition](chunks.png)" in text and "| chunks |" in text and "report:" in proc.stdout
    assert (tmp_path / "plan" / "plan.json").is_file() and list((tmp_path / "plan" / "gcode").glob("*.gcode"))
    data = json.loads((tmp_path / "results.json").read_text())
    assert {c["controller"] for c in data["results"]} >= {"se3"}
    assert json.loads((tmp_path / "print_se3" / "metrics.json").read_text())["sim_seconds"] >= 59.0
