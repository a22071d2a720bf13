"""Benchmark of multi-DoF printing, measured: overhang analysis and a simulated print per built-in and slicer mode.

For each built-in (dome, arch, bridge by default), chunked with its packaged config
(``configs/<name>.yaml``: fleet and search), and each slicer mode (planar, base-parallel, auto):

(a) **analysis**: the unsupported overhang area of the whole plan, cm^2, from
:func:`aerial_print_env.geometry.overhang.plan_builds` (each chunk supported by the ground, its base
cut and the chunks printed before it; overhang limit 45 deg), and for the printed chunk its
overhang and its analytic staircase (area-weighted mean cusp h |n . d|, mm);

(b) **simulated print** of one chunk per built-in: the chunk with the most unsupported overhang
under planar layers (the same chunk in every mode), sliced in that mode along the direction the
plan gives it (:func:`aerial_print_env.slicing.plan_slicer.slice_chunks`), printed from its
first move by its UAV in MuJoCo with the chunks before it in print order laid as support
(``FleetSim.reset(prelaid=...)``: ideal beads of their toolpaths in the same mode), in the
``nominal`` scenario (configs/nominal.yaml: calm, no noise, no motor lag) with the **actuated
arm in every mode** (the yaw and the arm joint follow each move's tool axis; planar layers then
simply keep it vertical), so that controller and settings are the same across modes; classical
control (no residual), seed 0, run until the chunk's track ends. Reported from the beads:

* ``unsup %``: the share of the chunk's material that the support model
  (:mod:`aerial_print_env.sim.support`) found unsupported (it fell);
* ``surf p95`` / ``surf mean``: the **surface error** (:mod:`aerial_print_env.sim.surface_error`):
  points sampled evenly (one per (w/2)^2, at most 20 000) on the chunk's finished outer surface (its
  mesh faces on none of its cut planes and not on the ground), and at each the distance along the
  surface normal from the design surface to where the printed material ends (excess) or begins
  (gap), the material being the beads as laid, each a prism one bead width w wide and one layer h
  high behind the nozzle tip along its tool axis, consecutive beads joined into straight strips.
  Planar layers on a wall leaning theta from vertical leave steps of +- (h / 2) sin(theta); the
  figure is the 95th percentile (and mean) of the magnitude, mm, capped at 1.5 w where no material
  is near. Fallen beads count where they were laid (what fell is the ``unsup`` column); ``mean held``
  is the mean with them removed (the surface as it would stand). A bead cannot fill a corner:
  within about w / 2 of a sharp edge of the chunk (its own edges and its seams with the cut planes)
  the error is the bead's rounding, not the layers' staircase, so ``p95 faces`` is the p95 over the
  points at least w / 2 from every edge where faces meet at more than 30 deg
  (:func:`~aerial_print_env.sim.surface_error.edge_distance`): the staircase alone;
* ``RMS mm``: the nozzle/bead deviation from the planned move (``rms_mm`` of
  :func:`aerial_print_env.envs.reward.episode_metrics`), and ``axis RMS``: the RMS angle between the
  flown and the planned tool axis while extruding, degrees;
* simulated and wall seconds of the print (one process; a shared machine inflates wall time).

Targets (issue #13), checked and reported, not tuned for: with auto, unsupported material at most
1 % on the bridge (the overhanging built-in) and at most half of planar's; surface-error p95 on the
dome lower with auto than with planar (checked on the whole surface and off the edges).

    python benchmarks/bench_multidof.py [--builtins dome arch bridge] [--modes planar base-parallel auto]
        [--json benchmarks/results/multidof.json] [--figure docs/img/multidof_side_by_side.png]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from aerial_print_env.config import Config, load_config
from aerial_print_env.config.schema import from_mapping, merge, to_mapping
from aerial_print_env.envs.reward import episode_metrics
from aerial_print_env.envs.single import single_chunk_graph
from aerial_print_env.geometry import builtin_mesh, chunk_mesh
from aerial_print_env.geometry.overhang import exposed_mask, plan_builds
from aerial_print_env.geometry.plan import Chunk, ChunkPlan
from aerial_print_env.planning import build_task_graph
from aerial_print_env.sim.metrics import PathDistance
from aerial_print_env.sim.mission import Phase
from aerial_print_env.sim.references import extrusion_arc, print_track
from aerial_print_env.sim.surface_error import bead_segments, edge_distance, sample_surface, surface_deviation
from aerial_print_env.sim.world import FleetSim, rates
from aerial_print_env.slicing.plan_slicer import slice_chunks
from aerial_print_env.slicing.toolpath import Toolpath

MODES = ("planar", "base-parallel", "auto")
SEED = 0
ROOT = Path(__file__).resolve().parent.parent


def mode_config(name: str, mode: str) -> Config:
    """The built-in's packaged config in slicer ``mode``, the nominal scenario with the actuated arm."""
    nominal = to_mapping(load_config("nominal").scenario)
    return load_config(name, {"slicer": {"mode": mode}, "scenario": merge(nominal, {"arm_mode": "actuated"}),
                              "env": {"control_mode": "classical"}})


def outer_surface(chunk: Chunk) -> np.ndarray:
    """Faces of the chunk on the finished print's outer surface: on none of its cut planes, not on the ground."""
    tri = chunk.mesh.vertices[chunk.mesh.faces]
    ground = (np.abs(tri[:, :, 2]) < 1e-6).all(axis=1)
    return exposed_mask(chunk) & ~ground


def bead_axes(tp: Toolpath, ref: np.ndarray) -> np.ndarray:
    """The planned tool axis of each bead: that of the extruding move at its reference path position."""
    ext = np.flatnonzero(tp.extruding)
    arc = extrusion_arc(tp)[ext]
    fallback = np.median(tp.tool_axis[ext], axis=0)
    idx = np.clip(np.searchsorted(arc, np.nan_to_num(ref, nan=-1.0), side="right") - 1, 0, len(ext) - 1)
    axes = tp.tool_axis[ext][idx]
    axes[~np.isfinite(ref)] = fallback
    return axes


def surface_error(chunk: Chunk, tp: Toolpath, centre: np.ndarray, ref: np.ndarray, fell: np.ndarray,
                  spacing: float, w: float, h: float) -> dict:
    """Surface-error figures (mm) of a chunk's printed beads (in laying order), with and without the fallen ones."""
    pts, nrm = sample_surface(chunk.mesh, outer_surface(chunk), 0.5 * w, seed=SEED, max_points=20_000)
    axes = bead_axes(tp, ref)
    faces = edge_distance(chunk.mesh, pts) >= 0.5 * w
    out = {"surface_points": int(len(pts)), "surface_points_faces": int(faces.sum())}

    def p95(x: np.ndarray) -> float:
        return float(np.percentile(x, 95) * 1e3) if len(x) else 0.0

    for key, keep in (("", np.ones(len(centre), bool)), ("_held", ~fell)):
        a, b, d = bead_segments(centre[keep], axes[keep], max_gap=2.0 * spacing)
        dev = np.abs(surface_deviation(pts, nrm, a, b, d, w, h))
        out[f"surf_p95_mm{key}"] = p95(dev)
        out[f"surf_p95_faces_mm{key}"] = p95(dev[faces])
        out[f"surf_mean_mm{key}"] = float(dev.mean() * 1e3) if len(dev) else 0.0
    return out


def print_chunk(config: Config, plan: ChunkPlan, toolpaths: dict[int, Toolpath], cid: int) -> tuple[dict, dict]:
    """Print chunk ``cid`` alone with the chunks before it prelaid; its figures and its beads (for the picture)."""
    t0 = time.perf_counter()
    graph = build_task_graph(plan, config, toolpaths)
    sub, uav = single_chunk_graph(graph, cid)
    dt, _, _ = rates(config)
    track = print_track(toolpaths[cid], config, dt, chunk=cid)
    fleet = to_mapping(config.fleet)
    fleet.update(count=1, capacity_l=[sub.capacities_m3[0] * 1e3])
    cfg = from_mapping(Config, merge(to_mapping(config), {"fleet": fleet}))
    sim = FleetSim(cfg, sub, {cid: track}, {c.id: c.mesh for c in plan.chunks})
    order = {c.id: c.order for c in plan.chunks}
    before = {c: toolpaths[c] for c in order if order[c] < order[cid]}
    sim.reset(SEED, print_start={0: (cid, 0)}, prelaid=before)
    t_setup = time.perf_counter() - t0
    t0 = time.perf_counter()
    limit = 1.5 * len(track.rows) * dt + 60.0
    while sim.time < limit:
        sim.step()
        if sim.nan_reason or sim.failure[0] or sim.mission.phase[0] != Phase.PRINT:
            break
    sim.finish()
    wall = time.perf_counter() - t0
    w = cfg.slicer.bead_width
    whole, _ = episode_metrics(sim, {cid: PathDistance(toolpaths[cid], w)})
    dep = sim.deposition
    mine = (dep.chunk == cid) & (dep.uav >= 0)
    centre, fell = dep.centre[mine].copy(), dep.unsupported[mine].copy()
    t1 = time.perf_counter()
    surf = surface_error(next(c for c in plan.chunks if c.id == cid), toolpaths[cid], centre, dep.ref[mine], fell,
                         dep.spacing, w, cfg.slicer.layer_height)
    fig = {"centre": centre, "fell": fell, "prelaid": dep.centre[dep.uav < 0].copy()}
    return {"unsupported_pct": 100.0 * whole["unsupported"], **surf, "rms_mm": whole["rms_mm"],
            "tool_axis_rms_deg": whole["tool_axis_rms_deg"], "beads": int(mine.sum()),
            "material_l": float(dep.volume[mine].sum() * 1e3), "crashes": whole["crashes"],
            "finished": bool(sim.mission.phase[0] != Phase.PRINT and not sim.failure[0]),
            "sim_s": float(sim.time), "wall_s": wall, "setup_s": t_setup,
            "surface_s": time.perf_counter() - t1}, fig


def run(name: str, modes: tuple[str, ...]) -> tuple[dict, dict]:
    """Analysis and print of one built-in in every mode; its figures and the beads per mode."""
    base = mode_config(name, "planar")
    plan = chunk_mesh(builtin_mesh(name), base)
    planar = plan_builds(plan, base.slicer)
    cid = max(planar, key=lambda c: planar[c].chosen.overhang_m2)
    rows, beads = {}, {}
    for mode in modes:
        cfg = mode_config(name, mode)
        builds = plan_builds(plan, cfg.slicer)
        toolpaths = slice_chunks(plan, cfg.slicer)
        res, fig = print_chunk(cfg, plan, toolpaths, cid)
        rows[mode] = {"overhang_cm2": sum(b.chosen.overhang_m2 for b in builds.values()) * 1e4,
                      "chunk_overhang_cm2": builds[cid].chosen.overhang_m2 * 1e4,
                      "chunk_stair_analysis_mm": builds[cid].chosen.staircase_m * 1e3,
                      "chunk_direction": builds[cid].chosen.name, **res}
        beads[mode] = fig
    order = {c.id: c.order for c in plan.chunks}
    info = {"chunks": len(plan.chunks), "printed_chunk": int(cid), "printed_order": int(order[cid]),
            "prelaid": sorted(int(c) for c in order if order[c] < order[cid]), "modes": rows}
    return info, beads


HEADER = (f"  {'mode':<14} {'plan ovh':>8} {'chunk ovh':>9} {'direction':<18} {'stair an':>8} {'unsup %':>7}"
          f" {'surf p95':>8} {'surf mean':>9} {'p95 faces':>9} {'mean held':>9} {'RMS mm':>6} {'axis RMS':>8}"
          f" {'sim s':>6}"
          f" {'wall s':>6}")


def row_text(mode: str, r: dict) -> str:
    """One line of the table."""
    return (f"  {mode:<14} {r['overhang_cm2']:>8.1f} {r['chunk_overhang_cm2']:>9.1f} {r['chunk_direction']:<18}"
            f" {r['chunk_stair_analysis_mm']:>8.2f} {r['unsupported_pct']:>7.2f} {r['surf_p95_mm']:>8.2f}"
            f" {r['surf_mean_mm']:>9.2f} {r['surf_p95_faces_mm']:>9.2f} {r['surf_mean_mm_held']:>9.2f}"
            f" {r['rms_mm']:>6.2f} {r['tool_axis_rms_deg']:>8.2f} {r['sim_s']:>6.0f} {r['wall_s']:>6.0f}"
            + ("" if r["finished"] else "  NOT FINISHED") + (f"  crashes {r['crashes']}" if r["crashes"] else ""))


def targets(results: dict) -> list[str]:
    """The issue's targets, met or not (only those whose rows were run)."""
    out = []
    bridge = results.get("bridge", {}).get("modes", {})
    if "auto" in bridge:
        u = bridge["auto"]["unsupported_pct"]
        out.append(f"bridge auto unsupported <= 1 %: {u:.2f} % -> {'met' if u <= 1.0 else 'MISSED'}")
        if "planar" in bridge:
            p = bridge["planar"]["unsupported_pct"]
            out.append(f"bridge auto unsupported <= half of planar's ({p:.2f} % / 2 = {p / 2:.2f} %): {u:.2f} %"
                       f" -> {'met' if u <= p / 2 else 'MISSED'}")
    dome = results.get("dome", {}).get("modes", {})
    if "auto" in dome and "planar" in dome:
        for key, where in (("surf_p95_mm", "whole surface"), ("surf_p95_faces_mm", "off the edges")):
            a, p = dome["auto"][key], dome["planar"][key]
            out.append(f"dome surface-error p95 auto < planar ({where}): {a:.2f} mm vs {p:.2f} mm"
                       f" -> {'met' if a < p else 'MISSED'}")
    return out


def side_by_side(name: str, info: dict, beads: dict, path: Path) -> None:
    """The printed chunk in planar and auto: 3-D bead centres (fallen beads red) over a vertical section."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    modes = [m for m in ("planar", "auto") if m in beads]
    fig = plt.figure(figsize=(6.5 * len(modes), 11))
    for j, mode in enumerate(modes):
        r, b = info["modes"][mode], beads[mode]
        c, fell = b["centre"], b["fell"]
        title = (f"{name} chunk {info['printed_chunk']}, {mode} ({r['chunk_direction']})\n"
                 f"unsupported {r['unsupported_pct']:.2f} %, surface p95 {r['surf_p95_mm']:.2f} mm,"
                 f" RMS {r['rms_mm']:.2f} mm, axis {r['tool_axis_rms_deg']:.2f} deg")
        ax = fig.add_subplot(2, len(modes), j + 1, projection="3d")
        pre = b["prelaid"][:: max(1, len(b["prelaid"]) // 6000)]
        ax.scatter(*pre.T, s=0.3, c="0.8", alpha=0.3, label="prelaid chunks")
        ok = c[~fell][:: max(1, int((~fell).sum()) // 12000)]
        ax.scatter(*ok.T, s=0.5, c="tab:blue", alpha=0.5, label="held")
        ax.scatter(*c[fell].T, s=2.0, c="red", label=f"fell ({int(fell.sum())} beads)")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.legend(loc="upper left", fontsize=7, markerscale=6)
        lo, hi = c.min(axis=0), c.max(axis=0)
        span = float((hi - lo).max()) / 2
        mid = (lo + hi) / 2
        ax.set_xlim(mid[0] - span, mid[0] + span)
        ax.set_ylim(mid[1] - span, mid[1] + span)
        ax.set_zlim(max(mid[2] - span, 0.0), mid[2] + span)
        # the section: beads within a bead width of the vertical plane through the chunk's centre, across its long side
        axs = fig.add_subplot(2, len(modes), len(modes) + j + 1)
        along = 0 if (hi - lo)[0] >= (hi - lo)[1] else 1
        near = np.abs(c[:, 1 - along] - mid[1 - along]) < 0.01
        axs.scatter(c[near & ~fell, along], c[near & ~fell, 2], s=3, c="tab:blue", label="held")
        axs.scatter(c[near & fell, along], c[near & fell, 2], s=5, c="red", label="fell")
        axs.set_aspect("equal")
        axs.set_xlabel(f"{'xy'[along]} [m]")
        axs.set_ylabel("z [m]")
        axs.set_title(f"section {'yx'[along]} = {mid[1 - along]:.2f} m (beads within 1 cm): the layers", fontsize=9)
        axs.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--builtins", nargs="+", default=["dome", "arch", "bridge"])
    ap.add_argument("--modes", nargs="+", default=list(MODES), choices=MODES)
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks" / "results" / "multidof.json")
    ap.add_argument("--figure", type=Path, default=ROOT / "docs" / "img" / "multidof_side_by_side.png")
    ap.add_argument("--figure-builtin", default="bridge", help="the built-in drawn in --figure")
    args = ap.parse_args()
    print(f"# bench_multidof: nominal scenario, actuated arm in every mode, classical control, seed {SEED};"
          f" overhang limit 45 deg; {os.cpu_count()} CPUs")
    print("# plan ovh: unsupported overhang of the whole plan (analysis), cm^2; chunk ovh, stair an: the printed"
          " chunk's overhang (cm^2) and analytic mean cusp (mm);")
    print("# unsup %, surf p95/mean (mm), p95 faces (>= w/2 from sharp edges), mean held (fallen beads removed),"
          " RMS (nozzle/bead, mm), axis RMS (deg): from the simulated print of that chunk")
    results = {}
    for name in args.builtins:
        t0 = time.perf_counter()
        info, beads = run(name, tuple(args.modes))
        results[name] = info
        print(f"{name}: {info['chunks']} chunks; printed chunk {info['printed_chunk']} (print order"
              f" {info['printed_order']}, most planar overhang), prelaid {info['prelaid']}"
              f" ({time.perf_counter() - t0:.0f} s)")
        print(HEADER)
        for mode, r in info["modes"].items():
            print(row_text(mode, r), flush=True)
        if name == args.figure_builtin and args.figure:
            side_by_side(name, info, beads, args.figure)
            print(f"  picture: {args.figure.relative_to(ROOT) if args.figure.is_relative_to(ROOT) else args.figure}")
    print("targets (issue #13):")
    for line in targets(results):
        print("  " + line)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"seed": SEED, "builtins": results, "targets": targets(results)}, indent=1))


if __name__ == "__main__":
    main()
