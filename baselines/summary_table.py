"""The README's evaluation table, from a committed ``results.json`` (by ``evaluate.py``).

    python baselines/summary_table.py                                   # baselines/results/results.json
    python baselines/summary_table.py out/evaluate/results.json --out table.md

Prints one Markdown table over every scenario and controller of the file (mean ± std over its
seeds for the RMS deviation, the means of the other figures) with the RMS change against ``se3``
over the seeds both hold;
``--out`` also writes it to a file.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from aerial_print_env.evaluation.results import Results

COLUMNS = (  # key, header, digits, with spread
    ("rms_mm", "RMS mm", 2, True),
    ("shape_rms_mm", "shape RMS mm", 2, False),
    ("p95_mm", "p95 mm", 2, False),
    ("within_1mm", "within 1 mm", 3, False),
    ("within_2p5mm", "within 2.5 mm", 3, False),
    ("coverage", "coverage", 3, False),
    ("extrusion_error", "extrusion error", 3, False),
    ("unsupported", "unsupported", 3, False),
    ("crashes", "crashes", 1, False),
)
NAMES = {"se3": "SE(3)", "se3_integral": "SE(3) + integral", "se3_dob": "SE(3) + nozzle DOB",
         "se3_fob": "SE(3) + nozzle DOB + force", "se3_fob_tick": "SE(3) + nozzle DOB + force per tick",
         "residual": "residual PPO"}


def _seed_text(seeds: list[int]) -> str:
    """``1000–1009 (10)`` for a run of seeds, else the list."""
    if not seeds:
        return "none"
    if seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}–{seeds[-1]} ({len(seeds)})"
    return f"{', '.join(map(str, seeds))} ({len(seeds)})"


def table(data: dict) -> str:
    """The Markdown table of a results.json document."""
    cells = data["results"]
    results = Results.from_json(data)  # its change_vs: the RMS change over the seeds both cells hold
    head = ["scenario", "controller", *[h for _, h, _, _ in COLUMNS], "RMS vs SE(3)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(["---", "---"] + ["---:"] * (len(head) - 2)) + "|"]
    for c in cells:
        s = c["summary"]
        row = [c["scenario"], NAMES.get(c["controller"], c["controller"])]
        for key, _, digits, spread in COLUMNS:
            mean = s.get(key, {}).get("mean")
            if mean is None or (isinstance(mean, float) and not math.isfinite(mean)):
                row.append("n/a")
                continue
            text = f"{mean:.{digits}f}" if key != "crashes" or mean != int(mean) else f"{int(mean)}"
            std = s[key].get("std")
            if spread and std is not None and math.isfinite(std):
                text += f" ± {std:.{digits}f}"
            row.append(text)
        change = results.change_vs("se3", c["controller"], c["scenario"], "rms_mm")
        row.append("—" if c["controller"] == "se3" or ("se3", c["scenario"]) not in results.cells
                   else "n/a" if not math.isfinite(change) else f"{100 * change:+.1f} %")
        lines.append("| " + " | ".join(row) + " |")
    seeds = sorted({s for c in cells for s in c["seeds"]})
    lines.append("")
    lines.append(f"Seeds {_seed_text(seeds)}; `{data['meta'].get('command', '')}`.")
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, nargs="?", default=Path(__file__).parent / "results" / "results.json")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    text = table(json.loads(args.results.read_text()))
    print(text, end="")
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
