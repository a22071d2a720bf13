"""Layer preview: a PNG of a few layers of a toolpath, walls and infill in their colours, travel faint."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from .layers import frame_basis
from .toolpath import MoveType, Toolpath
from ..figures import save_figure

STYLE = {  # kind: (colour, line width in points, alpha, label)
    MoveType.WALL_OUTER: ("#1f3b8c", 1.6, 1.0, "outer wall"),
    MoveType.WALL_INNER: ("#5b9bd5", 1.3, 1.0, "inner wall"),
    MoveType.FILL: ("#e07b28", 0.9, 0.9, "infill"),
    MoveType.SKIN: ("#c0392b", 0.9, 0.9, "skin"),
    MoveType.SUPPORT: ("#2e8b57", 0.9, 0.9, "support"),
    MoveType.OTHER: ("#8e44ad", 0.9, 0.9, "other"),
    MoveType.TRAVEL: ("#808080", 0.5, 0.35, "travel"),
}


def pick_layers(toolpath: Toolpath, count: int = 4) -> list[int]:
    """``count`` layers spread over the toolpath: first, last and evenly between."""
    layers = np.unique(toolpath.layer[toolpath.extruding])
    if len(layers) == 0:
        return []
    idx = np.unique(np.round(np.linspace(0, len(layers) - 1, min(count, len(layers)))).astype(int))
    return [int(layers[i]) for i in idx]


def preview_layers(toolpath: Toolpath, path: str | Path, *, layers: Sequence[int] | None = None,
                   title: str = "", bead_width: float | None = None) -> Path:
    """Draw the chosen layers (default: four spread ones) in the layer plane and save a PNG.

    With ``bead_width`` (m) the extrusion lines are drawn at half the bead's true width, so the
    picture shows how the beads cover the section.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    chosen = list(layers) if layers is not None else pick_layers(toolpath)
    if not chosen:
        raise ValueError("the toolpath has no extruding layer to preview")
    axis = toolpath.tool_axis[0] if len(toolpath) else np.array([0.0, 0.0, 1.0])
    basis = np.eye(3) if np.allclose(axis, [0, 0, 1]) else frame_basis(axis)
    cols = 2 if len(chosen) > 1 else 1
    rows = (len(chosen) + cols - 1) // cols
    lo = (toolpath.start[toolpath.extruding] @ basis.T)[:, :2].min(axis=0)
    hi = (toolpath.start[toolpath.extruding] @ basis.T)[:, :2].max(axis=0)
    pad = 0.05 * float(np.max(hi - lo)) + 1e-3
    panel = 4.6
    aspect = float(np.clip((hi[1] - lo[1] + 2 * pad) / (hi[0] - lo[0] + 2 * pad), 0.4, 2.0))
    fig, axes = plt.subplots(rows, cols, figsize=(panel * cols, (panel * aspect + 0.8) * rows + 1.0), squeeze=False)
    span_mm = float(np.max(hi - lo) + 2 * pad) * 1e3
    bead_pt = None if bead_width is None else 0.5 * bead_width * 1e3 * (panel * 0.8 * 72) / span_mm
    for ax in axes.flat[len(chosen):]:
        ax.set_visible(False)
    for ax, layer in zip(axes.flat, chosen):
        on = toolpath.layer == layer
        a = (toolpath.start[on] @ basis.T) * 1e3
        b = (toolpath.end[on] @ basis.T) * 1e3
        kinds = toolpath.kind[on]
        for kind in (MoveType.TRAVEL, MoveType.FILL, MoveType.SKIN, MoveType.SUPPORT, MoveType.OTHER,
                     MoveType.WALL_INNER, MoveType.WALL_OUTER):
            m = kinds == kind
            if m.any():
                colour, width, alpha, _ = STYLE[kind]
                if bead_pt is not None and kind != MoveType.TRAVEL:
                    width = max(bead_pt, 0.5)
                lc = LineCollection(np.stack([a[m, :2], b[m, :2]], axis=1), colors=colour, linewidths=width,
                                    alpha=alpha, linestyles="dashed" if kind == MoveType.TRAVEL else "solid")
                ax.add_collection(lc)
        height = float(np.median(b[:, 2])) if len(b) else 0.0
        where = "z" if np.allclose(basis, np.eye(3)) else "n.p"
        ax.set_title(f"layer {layer}  ({where} = {height:.0f} mm)", fontsize=10)
        ax.set_xlim((lo[0] - pad) * 1e3, (hi[0] + pad) * 1e3)
        ax.set_ylim((lo[1] - pad) * 1e3, (hi[1] + pad) * 1e3)
        ax.set_aspect("equal")
        ax.set_xlabel("u [mm]" if not np.allclose(basis, np.eye(3)) else "x [mm]")
        ax.set_ylabel("v [mm]" if not np.allclose(basis, np.eye(3)) else "y [mm]")
        ax.tick_params(labelsize=8)
    handles = [Line2D([], [], color=STYLE[k][0], lw=2, alpha=STYLE[k][2], label=STYLE[k][3],
                      ls="--" if k == MoveType.TRAVEL else "-")
               for k in (MoveType.WALL_OUTER, MoveType.WALL_INNER, MoveType.FILL, MoveType.TRAVEL)]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=9, frameon=False)
    if title:
        fig.suptitle(title, fontsize=11)
    return save_figure(fig, path, dpi=110, rect=(0, 0.05, 1, 0.96 if title else 1))
