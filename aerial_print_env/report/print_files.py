"""What a fleet print leaves on disk: ``metrics.json``, ``beads.ply``, ``final.png`` and ``poses.npz``.

Written by ``aerial-print simulate`` and by the demo's fleet prints alike (one writer, so both
produce the same files).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

from ..viewer.recording import POSE_FILE

if TYPE_CHECKING:
    import numpy as np

    from ..viewer.recording import PoseRecorder


def part_camera(sim) -> dict:  # noqa: ANN001
    """A camera that frames the printed part."""
    import numpy as np

    lo = np.min([t.extent_lo for t in sim.graph.tasks], axis=0)
    hi = np.max([t.extent_hi for t in sim.graph.tasks], axis=0)
    centre = (lo + hi) / 2
    size = float(np.max(hi - lo))
    return {"lookat": centre, "distance": 2.2 * size + 0.3, "azimuth": 135.0, "elevation": -28.0}


def bead_deviation_mm(env) -> "np.ndarray":  # noqa: ANN001
    """Each bead's distance to the planned move it was meant to be (mm; NaN: no path for its chunk)."""
    from ..sim.metrics import bead_deviations

    dep = env.sim.deposition
    n = dep.count
    return bead_deviations(env.paths, dep.centre[:n], dep.chunk[:n], dep.ref[:n]) * 1000.0


def write_results(env, out: Path, interrupted: bool, wall: float, setup_s: float,  # noqa: ANN001
                  steps: int, render: bool = True, recorder: "PoseRecorder | None" = None) -> tuple[dict, "np.ndarray"]:
    """metrics.json, beads.ply, (unless ``render`` is False) final.png and (with a ``recorder``)
    poses.npz for the episode so far; returns what metrics.json holds (non-finite figures as None)
    and each bead's deviation, mm (:func:`bead_deviation_mm`, computed once here)."""
    from ..envs.reward import episode_metrics

    sim = env.sim
    sim.deposition.finish()
    whole, per = episode_metrics(sim, env.paths)
    doc = {
        "scenario": env.config.scenario.name,
        "interrupted": interrupted,
        "sim_seconds": sim.time,
        "wall_seconds": wall,
        "realtime_factor": sim.time / wall if wall > 0 else None,
        "setup_seconds": setup_s,
        "steps": steps,
        "makespan_planned_s": env.assets.graph.makespan_s,
        "whole": whole,
        "chunks": {str(k): v for k, v in per.items()},
        "crashes": whole["crash_events"],
    }
    text = json.dumps(doc, indent=2, allow_nan=False, default=_plain)
    (out / "metrics.json").write_text(text + "\n")
    sim.deposition.save_ply(out / "beads.ply")
    deviation_mm = bead_deviation_mm(env)
    if recorder is not None:
        recorder.save(out / POSE_FILE, sim, deviation_mm)
    if render:
        final_png(sim, out / "final.png")
    print(f"wrote {out / 'metrics.json'}, {out / 'beads.ply'}" + (f", {out / 'final.png'}" if render else "")
          + (f", {out / POSE_FILE}" if recorder is not None else "") +
          f" ({whole['beads']} beads, coverage {whole['coverage']:.3f}, RMS {whole['rms_mm']:.2f} mm,"
          f" within 1 mm {whole['within_1mm']:.3f}, unsupported {whole['unsupported']:.3f},"
          f" {whole['crashes']} crashes{', interrupted' if interrupted else ''})")
    return json.loads(text), deviation_mm


def _plain(x):  # noqa: ANN001, ANN202
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if hasattr(x, "item"):
        return x.item()
    raise TypeError(f"not JSON serialisable: {x!r}")


def final_png(sim, path: Path) -> None:  # noqa: ANN001
    """The printed structure (beads coloured by chunk): a MuJoCo render, or a matplotlib scatter
    where offscreen rendering is unavailable."""
    import imageio.v2 as imageio

    try:
        img = sim.render(1280, 720, camera=part_camera(sim), max_beads=30000)
        imageio.imwrite(path, img)
        return
    except Exception:
        pass
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..sim.deposition import chunk_colors

    dep = sim.deposition
    fig = plt.figure(figsize=(8, 6))
    ax = fig.add_subplot(projection="3d")
    if dep.count:
        step = max(1, dep.count // 30000)
        c = dep.centre[::step]
        ax.scatter(c[:, 0], c[:, 1], c[:, 2], s=2, c=chunk_colors(dep.chunk[::step]) / 255.0, depthshade=False)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title("printed beads by chunk")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
