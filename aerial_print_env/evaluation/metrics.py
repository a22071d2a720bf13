"""Episode metrics of a print and their mean and spread over seeds.

The environments report each episode's metrics in ``infos`` (``aerial_print_env.sim.metrics.PrintMetrics``
keys: ``rms_mm``, ``max_mm``, ``coverage``, ...);
this module names the ones the baselines compare, reads them from an info dict, and reduces a
list of per-seed records to mean, standard deviation, minimum and maximum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np


@dataclass(frozen=True)
class Metric:
    """One compared quantity: its key in the env's episode metrics, a label with its unit, and its sense."""

    key: str
    label: str
    lower_is_better: bool
    digits: int = 2
    optional: bool = False  # NaN when an episode does not report it (e.g. other within_* tolerances)


METRICS: tuple[Metric, ...] = (
    Metric("rms_mm", "RMS deviation (mm)", True, 2),
    Metric("shape_rms_mm", "shape RMS (mm)", True, 2),
    Metric("p95_mm", "p95 (mm)", True, 2),
    Metric("max_mm", "max (mm)", True, 2),
    Metric("within_1mm", "within 1 mm", False, 3, optional=True),
    Metric("within_2p5mm", "within 2.5 mm", False, 3, optional=True),
    Metric("coverage", "coverage", False, 3),
    Metric("precision", "precision", False, 3),
    Metric("extrusion_error", "extrusion error", True, 3),
    Metric("unsupported", "unsupported", True, 3),
    Metric("material_used_l", "material used (L)", False, 4),
    Metric("material_ratio", "material used / planned", False, 3),
    Metric("print_time_s", "print time (s)", True, 1),
    Metric("crashes", "crashes", True, 2),
)
METRIC_KEYS: tuple[str, ...] = tuple(m.key for m in METRICS)


class MetricsError(ValueError):
    """An episode's info lacks a metric the evaluation needs, or holds a non-number there."""


def episode_record(metrics: Mapping[str, Any], crashes: int) -> dict[str, float]:
    """The compared metrics of one episode, from the env's episode-metrics mapping and a crash count."""
    record: dict[str, float] = {}
    for m in METRICS:
        if m.key == "crashes":
            record[m.key] = float(crashes)
            continue
        if m.key not in metrics and m.optional:
            record[m.key] = math.nan
            continue
        if m.key not in metrics:
            raise MetricsError(
                f"episode metrics lack '{m.key}' (got keys: {', '.join(sorted(map(str, metrics)))})"
            )
        value = metrics[m.key]
        try:
            record[m.key] = float(value)
        except (TypeError, ValueError) as exc:
            raise MetricsError(f"episode metric '{m.key}' is not a number: {value!r}") from exc
    return record


def summarize(records: Sequence[Mapping[str, float]]) -> dict[str, dict[str, float]]:
    """Mean, std (population, over seeds), min, max and count of each metric over ``records``.

    Non-finite values (a metric undefined for an episode that laid no bead) are left out of that
    metric's statistics and counted in ``n_nan``.
    """
    if not records:
        raise ValueError("summarize needs at least one episode record, got none")
    out: dict[str, dict[str, float]] = {}
    for key in METRIC_KEYS:
        values = np.array([float(r[key]) for r in records if key in r], dtype=float)
        finite = values[np.isfinite(values)]
        stats = {"n": float(finite.size), "n_nan": float(values.size - finite.size)}
        if finite.size:
            stats.update(mean=float(finite.mean()), std=float(finite.std()),
                         min=float(finite.min()), max=float(finite.max()))
        else:
            stats.update(mean=math.nan, std=math.nan, min=math.nan, max=math.nan)
        out[key] = stats
    return out


def relative_change(candidate: float, reference: float) -> float:
    """(candidate - reference) / |reference|: negative means lower than the reference."""
    if not math.isfinite(reference) or reference == 0.0:
        return math.nan
    return (candidate - reference) / abs(reference)
