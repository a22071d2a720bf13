"""Pictures of a flight: desired vs measured nozzle path on one layer, nozzle error over time."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .runner import TrackResult
from ..figures import save_figure


def busiest_layer(result: TrackResult) -> int:
    """The layer with the most extruding samples (-1 when nothing was extruded)."""
    layers = result.layer[result.extruding]
    if len(layers) == 0:
        return -1
    vals, counts = np.unique(layers, return_counts=True)
    return int(vals[np.argmax(counts)])


def plot_track(result: TrackResult, path: str | Path, layer: int | None = None, title: str = "") -> Path:
    """Top view of one layer (the paper's Fig. 11): the G-code reference and the measured nozzle,
    and beside it a close-up around the largest error."""
    layer = busiest_layer(result) if layer is None else layer
    sel = result.extruding & (result.layer == layer) if layer >= 0 else result.extruding
    d, m = result.desired[sel] * 1e3, result.measured[sel] * 1e3
    err = result.error[sel] * 1e3
    fig, (ax, zoom) = plt.subplots(1, 2, figsize=(12, 5.5), gridspec_kw={"width_ratios": [2, 1]})
    for a in (ax, zoom):
        a.plot(d[:, 0], d[:, 1], "--", color="0.2", lw=1.2, label="reference (G-code)")
        a.plot(m[:, 0], m[:, 1], "-", color="tab:red", lw=0.9, alpha=0.85, label="measured nozzle")
        a.set_aspect("equal")
        a.set_xlabel("x [mm]")
        a.set_ylabel("y [mm]")
    if len(err):
        k = int(np.argmax(err))
        c, win = d[k], max(10.0, 4.0 * float(err.max()))
        zoom.set_xlim(c[0] - win, c[0] + win)
        zoom.set_ylim(c[1] - win, c[1] + win)
        zoom.plot([c[0], m[k, 0]], [c[1], m[k, 1]], "o-", color="tab:blue", ms=3, label="largest error")
        zoom.set_title(f"close-up: largest error {err.max():.2f} mm")
        ax.plot(*c[:2], "o", mfc="none", mec="tab:blue", ms=14)
    lay = "all layers" if layer < 0 else f"layer {layer}"
    ax.set_title(title or f"nozzle path, {lay}: RMS {result.rms_mm:.2f} mm, p95 {result.p95_mm:.2f} mm, "
                 f"{result.arm_mode} arm")
    ax.legend(loc="best", fontsize=8)
    zoom.legend(loc="best", fontsize=8)
    return save_figure(fig, path, dpi=120)


def plot_error(result: TrackResult, path: str | Path) -> Path:
    """Nozzle error (mm) over time, the extruding stretches shaded."""
    fig, ax = plt.subplots(figsize=(9, 3.6))
    e = result.error * 1e3
    ax.plot(result.t, e, lw=0.8, color="tab:blue", label="|nozzle - reference|")
    ymax = float(np.nanmax(np.where(np.isfinite(e), e, np.nan))) if len(e) else 1.0
    ax.fill_between(result.t, 0, ymax * 1.05, where=result.extruding, color="tab:orange", alpha=0.15,
                    step="mid", label="extruding")
    ax.axhline(result.rms_mm, color="k", ls=":", lw=1, label=f"RMS while extruding {result.rms_mm:.2f} mm")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("nozzle error [mm]")
    ax.set_ylim(0, ymax * 1.05 if ymax > 0 else 1.0)
    ax.set_xlim(result.t[0], result.t[-1])
    ax.legend(loc="upper right", fontsize=8)
    return save_figure(fig, path, dpi=130)
