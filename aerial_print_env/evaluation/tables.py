"""Writers of the evaluation table: ``results.json``, ``results.csv`` and ``results.md``.

Each file is written to a temporary name and renamed, so an interrupted run never leaves a
half-written table; NaN (a metric undefined for every seed) becomes ``null`` in JSON, an empty
field in CSV and ``n/a`` in Markdown.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path
from typing import Any

from .metrics import METRICS
from .results import Results


def _atomic_write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    return path


def _jsonable(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return value


def results_json(results: Results) -> str:
    """The ``results.json`` text (strict JSON: NaN as null)."""
    return json.dumps(_jsonable(results.to_json()), indent=2, allow_nan=False) + "\n"


def results_csv(results: Results) -> str:
    """One row per controller and scenario: seed count, then mean and std of each metric."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    header = ["controller", "scenario", "n_seeds"]
    for m in METRICS:
        header += [f"{m.key}_mean", f"{m.key}_std"]
    writer.writerow(header)
    for cell in results.filled():
        summary = cell.summary()
        row: list[Any] = [cell.controller, cell.scenario, len(cell.seeds)]
        for m in METRICS:
            for stat in ("mean", "std"):
                v = summary[m.key][stat]
                row.append("" if not math.isfinite(v) else repr(round(v, 9)))
        writer.writerow(row)
    return buf.getvalue()


def _fmt(mean: float, std: float, digits: int) -> str:
    if not math.isfinite(mean):
        return "n/a"
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def results_markdown(results: Results, reference: str | None = "se3") -> str:
    """A Markdown table (mean ± std over seeds) per scenario, with the RMS change against ``reference``."""
    lines: list[str] = []
    for scenario in results.scenarios:
        cells = [c for c in results.filled() if c.scenario == scenario]
        seeds = sorted({s for c in cells for s in c.seeds})
        plural = "seed" if len(seeds) == 1 else "seeds"
        lines.append(f"### Scenario `{scenario}` ({len(seeds)} {plural}: {_seed_text(seeds)})")
        lines.append("")
        header = ["controller", *[m.label for m in METRICS]]
        has_ref = reference is not None and any(c.controller == reference for c in cells)
        if has_ref:
            header.append(f"RMS vs {reference}")
        lines.append("| " + " | ".join(header) + " |")
        lines.append("|" + "|".join(["---"] + ["---:"] * (len(header) - 1)) + "|")
        for cell in cells:
            summary = cell.summary()
            row = [f"`{cell.controller}`"]
            row += [_fmt(summary[m.key]["mean"], summary[m.key]["std"], m.digits) for m in METRICS]
            if has_ref:
                change = results.change_vs(reference, cell.controller, scenario, "rms_mm")
                row.append("—" if cell.controller == reference else
                           ("n/a" if not math.isfinite(change) else f"{100 * change:+.1f} %"))
            lines.append("| " + " | ".join(row) + " |")
        lines.append("")
    lines.append("Mean ± standard deviation over the seeds; lower is better for deviations, print time and crashes.")
    return "\n".join(lines) + "\n"


def _seed_text(seeds: list[int]) -> str:
    if seeds and seeds == list(range(seeds[0], seeds[-1] + 1)) and len(seeds) > 2:
        return f"{seeds[0]}–{seeds[-1]}"
    return ", ".join(map(str, seeds))


def write_tables(results: Results, out_dir: str | Path, reference: str | None = "se3") -> dict[str, Path]:
    """Write results.json, results.csv and results.md into ``out_dir``; return their paths."""
    out = Path(out_dir)
    return {
        "json": _atomic_write(out / "results.json", results_json(results)),
        "csv": _atomic_write(out / "results.csv", results_csv(results)),
        "md": _atomic_write(out / "results.md", results_markdown(results, reference)),
    }
