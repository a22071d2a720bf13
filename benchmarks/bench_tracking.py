"""Nozzle tracking on a dome chunk's layer: rigid, passive arm at 0.1, 0.2 m/s; actuated arm on a tilted chunk.

Chunks the built-in dome for the default fleet, slices the ground chunk with the built-in
slicer, takes its busiest layer (walls and infill) and flies it with one UAV in MuJoCo. Prints,
per case, the nozzle error while extruding (RMS, 95th percentile, largest, mm), the reference's
own largest deviation from the G-code polyline, and simulated seconds per wall second and per
CPU second of the process (one UAV, one core; the controller at 100 Hz, physics at 500 Hz). A last
row shows the quasi-static arm
inversion (body attitude from the nozzle's acceleration) for comparison. The ``actuated`` rows fly
the busiest base-parallel layer of the dome's first chunk on a tilted cut (tool axis 45 deg from the
vertical) with the actuated arm following the tool axis, and with the rigid arm for comparison;
every row reports the tool-axis error (RMS and largest angle between the flown and the G-code's
tool axis while extruding, degrees).

Targets: RMS <= 3 mm with a rigid arm at 0.1 m/s; actuated arm on the tilted layer at 0.1 m/s:
RMS <= 3 mm and tool axis RMS <= 3 deg; >= 100x real time.
Run: ``python benchmarks/bench_tracking.py [--ring] [--only-actuated] [--out DIR]`` (``--ring``: a
ring layer instead of the dome chunk, no chunker or slicer needed; ``--only-actuated``: just the
tilted-chunk rows).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from aerial_print_env.config import Config
from aerial_print_env.sim.track_plots import plot_error, plot_track
from aerial_print_env.sim.runner import fly_toolpath
from aerial_print_env.flight.shapes import ring_layer


def dome_layer(config: Config):
    """The busiest layer of the dome's ground chunk, and a label."""
    from aerial_print_env.geometry import builtin_mesh, chunk_mesh
    from aerial_print_env.slicing import slice_chunk

    t0 = time.perf_counter()
    plan = chunk_mesh(builtin_mesh("dome"), config)
    chunk = next(c for c in plan.chunks if c.base_plane is None)
    tp = slice_chunk(chunk, config.slicer)
    layers, counts = np.unique(tp.layer[tp.extruding], return_counts=True)
    layer = int(layers[np.argmax(counts)])
    sub = tp.select(tp.layer == layer)
    label = (f"dome chunk {chunk.id}, layer {layer}: {int(sub.extruding.sum())} extrusion moves, "
             f"{sub.length[sub.extruding].sum():.2f} m (chunked and sliced in {time.perf_counter() - t0:.1f} s)")
    return sub, chunk.uav, label


def tilted_layer(config: Config):
    """The busiest base-parallel layer of the dome's first chunk on a tilted cut, and a label."""
    from dataclasses import replace

    from aerial_print_env.geometry import builtin_mesh, chunk_mesh
    from aerial_print_env.slicing import slice_chunk

    t0 = time.perf_counter()
    plan = chunk_mesh(builtin_mesh("dome"), config)
    chunk = next(c for c in plan.chunks if c.base_plane is not None)
    tp = slice_chunk(chunk, replace(config.slicer, mode="base-parallel"))
    layers, counts = np.unique(tp.layer[tp.extruding], return_counts=True)
    layer = int(layers[np.argmax(counts)])
    sub = tp.select(tp.layer == layer)
    tilt = float(np.degrees(np.arccos(np.clip(sub.tool_axis[0, 2], -1.0, 1.0))))
    label = (f"dome chunk {chunk.id} (base-parallel, tool axis {tilt:.0f} deg from vertical), layer {layer}: "
             f"{int(sub.extruding.sum())} extrusion moves, {sub.length[sub.extruding].sum():.2f} m "
             f"(chunked and sliced in {time.perf_counter() - t0:.1f} s)")
    return sub, chunk.uav, label


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ring", action="store_true", help="fly a ring layer instead of a dome chunk layer")
    ap.add_argument("--only-actuated", action="store_true", help="only the actuated arm's rows on the tilted chunk")
    ap.add_argument("--out", type=Path, default=Path("out/bench_tracking"), help="folder for the pictures")
    args = ap.parse_args()
    config = Config()
    fleet = config.fleet
    args.out.mkdir(parents=True, exist_ok=True)
    header = (f"{'arm':<8} {'speed':>6} {'inversion':<13} {'RMS mm':>7} {'p95 mm':>7} {'max mm':>7} "
              f"{'ref dev mm':>10} {'axis RMS':>8} {'axis max':>8} {'sim s':>7} {'wall s':>7} {'x real':>7}"
              f" {'x cpu':>6}")
    groups = []
    if not args.only_actuated:
        if args.ring:
            tp, uav, label = ring_layer(0.30, 0.03, 0.006, (0.0, 0.0)), 0, "ring layer r=0.30 m, 3 walls"
            pad = (1.5, 0.0, 0.0)
        else:
            tp, uav, label = dome_layer(config)
            pad = fleet.pad_positions()[max(uav, 0)]
        cases = [(a, s, "stable") for a in ("rigid", "passive") for s in (0.1, 0.2)] + [("rigid", 0.1, "quasi-static")]
        groups.append((label, tp, pad, cases, ""))
    if not args.ring:
        tp, uav, label = tilted_layer(config)
        cases = [("actuated", 0.1, "stable"), ("actuated", 0.2, "stable"), ("rigid", 0.1, "stable")]
        groups.append((label, tp, fleet.pad_positions()[max(uav, 0)], cases, "_tilted"))
    out = {}
    for label, tp, pad, cases, suffix in groups:
        print(label)
        print(header)
        rows = []
        for arm, speed, inv in cases:
            res = fly_toolpath(tp, fleet, config.flight, arm_mode=arm, speed=speed, pad=pad, inversion=inv)
            s = res.summary()
            rows.append({"arm": arm, "speed": speed, **s})
            print(f"{arm:<8} {speed:>6.2f} {inv:<13} {res.rms_mm:>7.2f} {res.p95_mm:>7.2f} {res.max_mm:>7.2f} "
                  f"{res.reference_deviation_mm:>10.2f} {res.axis_rms_deg:>8.2f} {res.axis_max_deg:>8.2f} "
                  f"{res.sim_seconds:>7.1f} {res.wall_seconds:>7.2f} "
                  f"{res.realtime_factor:>7.0f} {s['realtime_factor_cpu']:>6.0f}"
                  + (f"  FAILED: {res.failure}" if res.failure else ""))
            if inv == "stable" and speed == 0.1:
                plot_track(res, args.out / f"track_{arm}{suffix}.png")
                plot_error(res, args.out / f"error_{arm}{suffix}.png")
        out[label] = rows
    (args.out / "bench_tracking.json").write_text(json.dumps({"groups": out}, indent=1))
    print(f"pictures and figures in {args.out}/ (timings on a shared 2-core machine are inflated by other load)")


if __name__ == "__main__":
    main()
