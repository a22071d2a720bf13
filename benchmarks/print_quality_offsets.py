"""What the print-quality figures say about known errors, on dome chunk 0 (no simulation).

Ideal beads (every half bead width on the chunk's G-code, each knowing its place on the path)
are moved by known offsets, or piled up where the nozzle lingers, or laid 2 cm above the part,
and measured as the environments measure a print: by correspondence (``rms_mm``), by shape
(nearest planned move, ``shape_rms_mm``, what the metric was before), material within 1 mm,
coverage, extrusion error and unsupported share. Usage::

    python benchmarks/print_quality_offsets.py --out benchmarks/results/print_quality_offsets.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from aerial_print_env.config import load_config
from aerial_print_env.geometry.builtins import builtin_mesh
from aerial_print_env.geometry.chunker import chunk_mesh
from aerial_print_env.sim.metrics import PathDistance, print_metrics
from aerial_print_env.sim.support import SupportMap
from aerial_print_env.sim.world import ideal_beads
from aerial_print_env.slicing import slice_chunk


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="also write the table (Markdown) here")
    args = ap.parse_args()
    cfg = load_config()
    w, h = cfg.slicer.bead_width, cfg.slicer.layer_height
    plan = chunk_mesh(builtin_mesh(cfg.mesh), cfg)
    tp = slice_chunk(next(c for c in plan.chunks if c.id == 0), cfg.slicer)
    path = PathDistance(tp, w)
    centre, vol = ideal_beads(tp, 0.5 * w)
    _, s = path.nearest(centre)
    seg = np.clip(np.searchsorted(path.arc_start, s, side="right") - 1, 0, len(path.a) - 1)
    side = np.cross(path.b[seg] - path.a[seg], [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    lo, hi = np.minimum(tp.start.min(0), tp.end.min(0)), np.maximum(tp.start.max(0), tp.end.max(0))

    def measure(c: np.ndarray, unsupported: np.ndarray | None = None) -> dict:
        _, m = print_metrics({0: path}, c, vol, np.zeros(len(vol)), np.zeros(len(vol), int), w, ref=s,
                             unsupported=unsupported, spacing=0.5 * w)
        return m.to_json()

    cases = {
        "ideal beads": measure(centre),
        "+3 mm up": measure(centre + [0, 0, 0.003]),
        "+6 mm up (one layer)": measure(centre + [0, 0, h]),
        "+10 mm sideways (one line)": measure(centre + 0.010 * side),
        "+10 mm along x": measure(centre + [0.010, 0, 0]),
    }
    linger = centre.copy()
    linger[500:700] = centre[500]  # the nozzle stood still for a metre of path while the material flowed
    cases["nozzle lingers 1 m of path"] = measure(linger)
    layer = np.searchsorted(np.unique(np.round(centre[:, 2], 6)), np.round(centre[:, 2], 6))
    top = layer >= layer.max() - 2
    sup = SupportMap(lo, hi, w, h, cfg.scenario.support.tolerance, cfg.scenario.support.min_fraction)
    high = centre + np.where(top[:, None], [0, 0, 0.02], 0.0)
    _, unsupported = sup.settle(high, vol)
    cases["top 3 layers 2 cm too high"] = measure(high, unsupported)
    keys = ("rms_mm", "shape_rms_mm", "p95_mm", "within_1mm", "coverage", "extrusion_error", "unsupported")
    lines = [f"| dome chunk 0 ({len(vol)} beads) | " + " | ".join(keys) + " |",
             "|---|" + "---:|" * len(keys)]
    for name, m in cases.items():
        lines.append(f"| {name} | " + " | ".join(f"{m[k]:.3f}" for k in keys) + " |")
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)


if __name__ == "__main__":
    main()
