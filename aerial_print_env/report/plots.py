"""Pictures of the baselines: the controllers' deviations, the training curve, the nozzle tracking."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..evaluation.results import Results
from ..figures import save_figure


def plot_controller_bars(results: Results, path: str | Path, metric: str = "rms_mm",
                         label: str = "RMS bead deviation (mm)") -> Path:
    """Mean ± std of ``metric`` per controller, grouped by scenario."""
    scenarios, controllers = results.scenarios, results.controllers
    if not scenarios:
        raise ValueError("no evaluated episode to plot")
    fig, ax = plt.subplots(figsize=(1.8 + 1.6 * len(scenarios) * max(len(controllers), 1) / 2, 3.6))
    width = 0.8 / len(controllers)
    for j, ctrl in enumerate(controllers):
        means, stds = [], []
        for s in scenarios:
            cell = results.cells.get((ctrl, s))
            summ = cell.summary()[metric] if cell is not None and cell.episodes else {"mean": math.nan, "std": 0}
            means.append(summ["mean"])
            stds.append(summ["std"])
        x = np.arange(len(scenarios)) + (j - (len(controllers) - 1) / 2) * width
        ax.bar(x, means, width, yerr=stds, capsize=3, label=ctrl)
    ax.set_xticks(np.arange(len(scenarios)), scenarios)
    ax.set_ylabel(label)
    ax.legend(frameon=False, fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    return save_figure(fig, path, dpi=130)


def plot_tracking(traces: Mapping[str, tuple[np.ndarray, np.ndarray]], path: str | Path,
                  bead_width_m: float | None = None, title: str = "",
                  ylabel: str = "nozzle tracking error (mm)") -> Path:
    """A deviation (mm) against time, one line per controller: nozzle from reference, or bead from plan.

    ``traces[name] = (t, error)`` with ``error`` of shape (T,) in metres, or (T, 3) vectors.
    """
    if not traces:
        raise ValueError("no trace to plot")
    fig, ax = plt.subplots(figsize=(6.5, 3.2))
    for name, (t, err) in traces.items():
        e = np.asarray(err, dtype=float)
        e = np.linalg.norm(e, axis=1) if e.ndim == 2 else np.abs(e)
        rms = float(np.sqrt(np.mean(e**2))) * 1e3 if len(e) else math.nan
        ax.plot(np.asarray(t), e * 1e3, lw=0.9, label=f"{name} (RMS {rms:.2f} mm)")
    if bead_width_m:
        ax.axhline(0.5 * bead_width_m * 1e3, color="k", ls=":", lw=0.8, label="half bead width")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(frameon=False, fontsize=8)
    return save_figure(fig, path, dpi=130)


def plot_layer_previews(layers: Sequence[tuple[str, np.ndarray]], path: str | Path, cols: int = 3) -> Path:
    """Top views of a few layers: ``layers[i] = (title, segments (M, 2, 2 or 3))`` in metres."""
    if not layers:
        raise ValueError("no layer to preview")
    from matplotlib.collections import LineCollection

    rows = math.ceil(len(layers) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.0 * cols, 3.0 * rows), squeeze=False)
    for ax in axes.flat:
        ax.set_axis_off()
    for ax, (name, seg) in zip(axes.flat, layers):
        seg = np.asarray(seg, dtype=float)[..., :2]
        ax.add_collection(LineCollection(seg, lw=0.6, color="tab:blue"))
        if len(seg):
            lo, hi = seg.reshape(-1, 2).min(0), seg.reshape(-1, 2).max(0)
            pad = 0.05 * max(float((hi - lo).max()), 1e-3)
            ax.set_xlim(lo[0] - pad, hi[0] + pad)
            ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_aspect("equal")
        ax.set_title(name, fontsize=8)
        ax.set_axis_on()
        ax.tick_params(labelsize=6)
    return save_figure(fig, path, dpi=130)


def plot_print_quality(prints: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]], path: str | Path,
                       vmax_mm: float = 3.0, max_beads: int = 40000, title: str = "",
                       labels: Mapping[str, str] | None = None) -> Path:
    """The printed part, one column per controller: above, a 3D view of the beads coloured by their
    deviation from the planned move they were meant to be (mm, colour bar up to ``vmax_mm``);
    below, every bead at its distance from the part's vertical axis against its height (a
    section through all sides at once), unsupported beads in red on top.

    ``prints[name] = (centre (M, 3) m, deviation (M,) m, unsupported (M,) bool)``; ``labels[name]``
    titles its column (default: the name and the share of unsupported beads).
    """
    if not prints:
        raise ValueError("no print to plot")
    n = len(prints)
    fig = plt.figure(figsize=(4.0 * n + 1.2, 7.2))
    fig.subplots_adjust(left=0.05, right=0.88, top=0.9, bottom=0.08, wspace=0.3, hspace=0.25)
    sc = None
    allc = np.concatenate([np.asarray(c).reshape(-1, 3) for c, _, _ in prints.values()])
    axis = 0.5 * (allc.min(axis=0) + allc.max(axis=0)) if len(allc) else np.zeros(3)
    for k, (name, (centre, dev, unsup)) in enumerate(prints.items()):
        centre, dev, unsup = np.asarray(centre).reshape(-1, 3), np.asarray(dev, float), np.asarray(unsup, bool)
        step = max(1, len(centre) // max_beads)
        c, d, u = centre[::step], dev[::step], unsup[::step]
        ok = np.isfinite(d) & ~u
        label = (labels or {}).get(name, f"{name}: {100 * float(unsup.mean()) if len(unsup) else 0:.1f} %"
                                         " of beads unsupported")
        ax = fig.add_subplot(2, n, k + 1, projection="3d")
        sc = ax.scatter(c[ok, 0], c[ok, 1], c[ok, 2], c=np.minimum(d[ok] * 1e3, vmax_mm), cmap="viridis",
                        vmin=0.0, vmax=vmax_mm, s=1.0, depthshade=False)
        ax.scatter(c[u, 0], c[u, 1], c[u, 2], c="red", s=2.0, depthshade=False)
        ax.set_title(label, fontsize=8)
        for setter, text in ((ax.set_xlabel, "x (m)"), (ax.set_ylabel, "y (m)"), (ax.set_zlabel, "z (m)")):
            setter(text, fontsize=7)
        ax.tick_params(labelsize=6)
        ax.view_init(elev=22, azim=-60)
        sec = fig.add_subplot(2, n, n + k + 1)
        r = np.hypot(c[:, 0] - axis[0], c[:, 1] - axis[1])
        sec.scatter(r[ok], c[ok, 2], c=np.minimum(d[ok] * 1e3, vmax_mm), cmap="viridis", vmin=0.0, vmax=vmax_mm,
                    s=0.5, rasterized=True)
        sec.scatter(r[u], c[u, 2], c="red", s=1.5, rasterized=True, label="unsupported")
        sec.set_xlabel("distance from the vertical axis (m)", fontsize=7)
        sec.set_ylabel("z (m)", fontsize=7)
        sec.tick_params(labelsize=6)
        sec.set_aspect("equal", adjustable="datalim")
        if u.any():
            sec.legend(frameon=False, fontsize=7, loc="lower left", markerscale=4)
    if sc is not None:
        cb = fig.colorbar(sc, cax=fig.add_axes((0.91, 0.3, 0.012, 0.4)))
        cb.set_label(f"bead deviation from its planned move (mm, capped at {vmax_mm:g})", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    return save_figure(fig, path, dpi=120, layout=False)
