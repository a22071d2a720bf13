"""Episode records and their summary over seeds."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from aerial_print_env.evaluation.metrics import (
    METRIC_KEYS, MetricsError, episode_record, relative_change, summarize)

BASE = {"rms_mm": 2.0, "shape_rms_mm": 1.5, "p95_mm": 4.0, "max_mm": 5.0, "within_1mm": 0.3, "within_2p5mm": 0.7,
        "coverage": 0.9, "precision": 0.8, "extrusion_error": 0.05, "unsupported": 0.0, "material_used_l": 0.1,
        "material_ratio": 1.0, "print_time_s": 30.0}


def test_episode_record_reads_every_metric_and_crashes():
    rec = episode_record({**BASE, "extra": "ignored"}, crashes=1)
    assert set(rec) == set(METRIC_KEYS)
    assert rec["crashes"] == 1.0 and rec["rms_mm"] == 2.0


def test_episode_record_names_a_missing_metric():
    with pytest.raises(MetricsError, match="coverage"):
        episode_record({k: v for k, v in BASE.items() if k != "coverage"}, 0)


def test_episode_record_refuses_a_non_number():
    with pytest.raises(MetricsError, match="rms_mm"):
        episode_record({**BASE, "rms_mm": "lots"}, 0)


@given(st.lists(st.floats(0, 100, allow_nan=False), min_size=1, max_size=20))
def test_summary_matches_mean_and_population_std(values):
    recs = [{**episode_record(BASE, 0), "rms_mm": v} for v in values]
    s = summarize(recs)["rms_mm"]
    mean = sum(values) / len(values)
    assert s["mean"] == pytest.approx(mean, abs=1e-9)
    assert s["std"] == pytest.approx(math.sqrt(sum((v - mean) ** 2 for v in values) / len(values)), abs=1e-7)
    assert s["min"] <= s["mean"] + 1e-9 <= s["max"] + 2e-9 and s["n"] == len(values)


def test_summary_leaves_out_nan_and_counts_it():
    recs = [episode_record(BASE, 0), {**episode_record(BASE, 0), "rms_mm": math.nan}]
    s = summarize(recs)["rms_mm"]
    assert s["n"] == 1 and s["n_nan"] == 1 and s["mean"] == 2.0


def test_summary_of_nothing_is_an_error():
    with pytest.raises(ValueError):
        summarize([])


def test_relative_change():
    assert relative_change(0.8, 1.0) == pytest.approx(-0.2)
    assert math.isnan(relative_change(1.0, 0.0))
