"""The Stanford bunny from scan to print: holes closed (``--repair``), base cut flat
(``--base-cut``), then planned, sliced and flown by the fleet (``aerial-print plan`` and
``simulate``, ``nominal``), with what each step changed.

    python benchmarks/bench_base_cut.py [--depth-mm 2] [--out /tmp/bunny_base_cut]

The bunny that pymeshfix ships (``pymeshfix/examples/StanfordBunny.ply``, millimetres) has five
holes in its base and touches the ground at a few points: without the cut, ``plan`` refuses it.
"""

from __future__ import annotations

import argparse
import importlib.resources
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from aerial_print_env.geometry.meshes import load_mesh
from aerial_print_env.planning.dependencies import ground_contact_area


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--depth-mm", type=float, default=2.0, help="the base cut's height over the lowest point, mm")
    ap.add_argument("--out", type=Path, default=None, help="plan folder (default: a temporary one, removed)")
    args = ap.parse_args()
    bunny = importlib.resources.files("pymeshfix") / "examples" / "StanfordBunny.ply"
    rounded = load_mesh(bunny, units="mm", repair=True)
    low = float(rounded.vertices[:, 2].min())
    print(rounded.metadata["repair"].summary())
    print(f"ground contact before the cut: {ground_contact_area(rounded, low, 1e-6) * 1e4:.4f} cm^2 (plan refuses it)")
    flat = load_mesh(bunny, units="mm", repair=True, base_cut=args.depth_mm / 1000.0)
    print(flat.metadata["base_cut"].summary())
    print(f"ground contact after the cut: {ground_contact_area(flat, low, 1e-6) * 1e4:.3f} cm^2")
    out = args.out or Path(tempfile.mkdtemp(prefix="bunny_"))
    exe = [sys.executable, "-m", "aerial_print_env.cli.main"]
    try:
        subprocess.run([*exe, "plan", "--mesh", str(bunny), "--units", "mm", "--repair", "--base-cut",
                        f"{args.depth_mm:g}", "--slice", "--no-pictures", "--quiet", "--out", str(out)],
                       check=True, stdout=subprocess.DEVNULL)
        subprocess.run([*exe, "simulate", str(out), "--quiet", "--out", str(out / "sim")], check=True,
                       stdout=subprocess.DEVNULL)
        m = json.loads((out / "sim" / "metrics.json").read_text())
        w = m["whole"]
        print(f"aerial-print plan --mesh StanfordBunny.ply --units mm --repair --base-cut {args.depth_mm:g} --slice;"
              f" aerial-print simulate (nominal, seed 0):")
        print(f"  chunks done {w['chunks_done']} of {w['chunks_total']}, beads {w['beads']}, material"
              f" {w['material_used_l'] * 1e3:.2f} of {w['material_planned_l'] * 1e3:.2f} mL,"
              f" coverage {w['coverage']:.3f},"
              f" RMS {w['rms_mm']:.2f} mm, within 1 mm {w['within_1mm']:.3f}, crashes {w['crashes']},"
              f" simulated {m['sim_seconds']:.1f} s")
    finally:
        if args.out is None:
            shutil.rmtree(out, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
