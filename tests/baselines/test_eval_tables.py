"""results.json, results.csv and results.md from a Results."""

import csv
import io
import json
import math

import pytest

from aerial_print_env.evaluation.metrics import METRICS
from aerial_print_env.evaluation.results import Results
from aerial_print_env.evaluation.tables import results_csv, results_markdown, write_tables


def _rec(rms, cov=0.9):
    return {"rms_mm": rms, "shape_rms_mm": rms, "p95_mm": 1.5 * rms, "max_mm": 2 * rms, "within_1mm": 0.5,
            "within_2p5mm": 0.9, "coverage": cov, "precision": 0.8, "extrusion_error": 0.05, "unsupported": 0.0,
            "material_used_l": 0.1, "material_ratio": 1.0, "print_time_s": 10.0, "crashes": 0.0}


@pytest.fixture
def results():
    r = Results(meta={"command": "test"})
    for seed, (a, b) in enumerate([(2.0, 1.5), (4.0, 2.5)]):
        r.add("se3", "disturbed", 100 + seed, _rec(a))
        r.add("residual", "disturbed", 100 + seed, _rec(b))
    r.add("se3", "nominal", 100, _rec(1.0))
    return r


def test_json_round_trip_and_layout(tmp_path, results):
    paths = write_tables(results, tmp_path)
    data = json.loads(paths["json"].read_text())
    cell = next(c for c in data["results"] if c["controller"] == "se3" and c["scenario"] == "disturbed")
    assert cell["seeds"] == [100, 101]
    assert cell["summary"]["rms_mm"]["mean"] == pytest.approx(3.0)
    assert cell["summary"]["rms_mm"]["std"] == pytest.approx(1.0)
    back = Results.from_json(data)
    assert back.mean("residual", "disturbed", "rms_mm") == pytest.approx(2.0)
    assert not list(tmp_path.glob("*.tmp"))


def test_json_has_no_nan(tmp_path):
    r = Results()
    r.add("se3", "nominal", 0, {**_rec(1.0), "rms_mm": math.nan})
    text = write_tables(r, tmp_path)["json"].read_text()
    assert "NaN" not in text and json.loads(text)["results"][0]["summary"]["rms_mm"]["mean"] is None


def test_csv_has_a_row_per_cell_with_mean_and_std(results):
    rows = list(csv.DictReader(io.StringIO(results_csv(results))))
    assert len(rows) == 3
    assert {f"{m.key}_{s}" for m in METRICS for s in ("mean", "std")} <= set(rows[0])
    res = next(r for r in rows if r["controller"] == "residual")
    assert float(res["rms_mm_mean"]) == pytest.approx(2.0) and res["n_seeds"] == "2"


def test_markdown_shows_spread_and_change_against_reference(results):
    md = results_markdown(results, reference="se3")
    assert "### Scenario `disturbed` (2 seeds: 100, 101)" in md
    assert "3.00 ± 1.00" in md
    assert "-33.3 %" in md  # residual 2.0 vs se3 3.0
    table_lines = [line for line in md.splitlines() if line.startswith("| `")]
    assert len(table_lines) == 3


def test_change_uses_only_common_seeds():
    r = Results()
    r.add("se3", "s", 1, _rec(1.0))
    r.add("se3", "s", 2, _rec(100.0))
    r.add("pol", "s", 1, _rec(0.5))
    assert r.change_vs("se3", "pol", "s", "rms_mm") == pytest.approx(-0.5)


def test_a_seed_twice_is_refused():
    r = Results()
    r.add("se3", "s", 1, _rec(1.0))
    with pytest.raises(ValueError, match="seed 1"):
        r.add("se3", "s", 1, _rec(1.0))


def test_results_with_nan_read_back(tmp_path):
    r = Results()
    r.add("se3", "nominal", 0, {**_rec(1.0), "rms_mm": math.nan})
    r.add("se3", "nominal", 1, _rec(2.0))
    back = Results.from_json(json.loads(write_tables(r, tmp_path)["json"].read_text()))
    eps = back.cells[("se3", "nominal")].episodes
    assert math.isnan(eps[0]["rms_mm"]) and eps[1]["rms_mm"] == 2.0


def test_the_summary_table_compares_over_the_seeds_both_hold(tmp_path):
    """An interrupted run leaves cells with different seeds: the change against SE(3) is over the
    seeds both hold, as results.md's; crashes keep a digit; the footer names the seeds it holds."""
    from .scripts import load_script

    r = Results(meta={"command": "evaluate.py"})
    for seed, rms in ((1000, 1.0), (1001, 2.0), (1005, 9.0)):
        r.add("se3", "nominal", seed, _rec(rms))
    for seed, rms in ((1000, 0.5), (1001, 1.0)):
        r.add("se3_integral", "nominal", seed, {**_rec(rms), "crashes": 0.5})
    text = load_script("summary_table").table(json.loads(write_tables(r, tmp_path)["json"].read_text()))
    assert "-50.0 %" in text  # 0.75 against 1.5 over seeds 1000 and 1001, not against 4.0 over all three
    assert "| 0.5 |" in text
    assert "Seeds 1000, 1001, 1005 (3)" in text


def test_an_unknown_scenario_fails_before_any_episode(tmp_path):
    from aerial_print_env.config import ConfigError
    from aerial_print_env.evaluation.config import load_eval_config
    from aerial_print_env.evaluation.controllers import ControllerSpec
    from aerial_print_env.evaluation.runner import evaluate

    ran = []

    def maker(scenario, spec):
        ran.append(scenario)
        raise AssertionError("no episode should run")

    with pytest.raises(ConfigError, match="unknown scenario 'bogus'"):
        evaluate([ControllerSpec("se3")], load_eval_config(None, {"seeds": [1], "scenarios": ["disturbed", "bogus"]}),
                 tmp_path, maker=maker, progress=False)
    assert ran == []
