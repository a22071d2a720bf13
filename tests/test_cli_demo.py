"""The end-to-end demo, quick: every stage runs and the report links what it made."""

import json

import pytest

from aerial_print_env.cli.main import build_parser


def test_demo_parser_defaults():
    args = build_parser().parse_args(["demo", "--quick"])
    assert args.quick and args.quick_seconds == 90.0 and args.scenario == "disturbed"


@pytest.mark.slow
def test_quick_demo_writes_the_report(tmp_path):
    from aerial_print_env.report.demo import SHIPPED_POLICY, run_demo

    policy = SHIPPED_POLICY if SHIPPED_POLICY.is_file() else None
    res = run_demo(tmp_path, quick=True, quick_print_s=60.0, policy=policy, progress=False,
                   overrides={"slicer": {"layer_height": 0.03, "first_layer_height": 0.03}})
    text = res.report.read_text()
    for name in ("chunks.png", "gantt.png", "final.png", "results.md", "report.md"):
        assert (tmp_path / name).is_file(), name
    assert "![Decomposition](chunks.png)" in text and "| chunks |" in text
    assert (tmp_path / "plan" / "plan.json").is_file() and list((tmp_path / "plan" / "gcode").glob("*.gcode"))
    data = json.loads((tmp_path / "results.json").read_text())
    assert {c["controller"] for c in data["results"]} >= {"se3"}
    assert json.loads((tmp_path / "print_se3" / "metrics.json").read_text())["sim_seconds"] >= 59.0
