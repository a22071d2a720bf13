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


def test_the_classical_prints_fly_their_own_law_in_the_policys_settings():
    """The shipped policy's base (se3_fob_tick's rule) and residual filter are its own: the demo's se3
    and se3_dob prints get its rate, scales and observation fields, not them (a DOB action on the
    force-observer base would apply the observer twice)."""
    from aerial_print_env.config import load_config
    from aerial_print_env.data import SHIPPED_POLICY
    from aerial_print_env.report.demo import _policy_config, shared_settings

    shared = shared_settings(SHIPPED_POLICY)
    assert shared["residual_base"] == "force_observer_tick"
    cfg = load_config("dome")
    classical = _policy_config(cfg, shared, learned=False).env
    learned = _policy_config(cfg, shared).env
    assert classical.residual_base == "none" and classical.residual_filter_s == 0.0
    assert learned.residual_base == "force_observer_tick" and learned.residual_filter_s == shared["residual_filter_s"]
    assert classical.policy_rate_hz == learned.policy_rate_hz == shared["policy_rate_hz"]
    assert classical.observe_disturbance and classical.error_filter_s == learned.error_filter_s
