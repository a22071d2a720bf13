"""benchmarks/demo_compare.py: a rerun of the demo equals the committed one but for its wall times."""

from __future__ import annotations

import importlib.util
import json
import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _script():
    spec = importlib.util.spec_from_file_location("demo_compare", ROOT / "benchmarks" / "demo_compare.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_wall_times_may_differ_and_nothing_else(tmp_path, capsys) -> None:
    mod = _script()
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
