"""benchmarks/demo_compare.py: a rerun of the demo equals the committed one but for its wall times."""

from __future__ import annotations

import json
import shutil

from tests.baselines.scripts import load_script


def test_wall_times_may_differ_and_nothing_else(tmp_path, capsys) -> None:
    mod = load_script("demo_compare", "benchmarks")
    run = tmp_path / "demo"
    shutil.copytree(mod.COMMITTED, run)
    metrics = run / "print_se3" / "metrics.json"
    data = json.loads(metrics.read_text())
    data["wall_seconds"] = 1.0  # another machine's speed
    metrics.write_text(json.dumps(data))
    assert mod.main([str(run)]) == 0
    assert "identical but wall times print_se3/metrics.json" in capsys.readouterr().out
    data["steps"] = data["steps"] + 1  # a result that moved
    metrics.write_text(json.dumps(data))
    assert mod.main([str(run)]) == 1
    (run / "results.md").unlink()
    assert mod.main([str(run)]) == 1 and "missing   results.md" in capsys.readouterr().out
