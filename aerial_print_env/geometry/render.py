"""Pictures of a chunk plan: the decomposition in colour (the paper's Fig. 7) and the BSP tree."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from .plan import BSPNode, ChunkPlan
from ..figures import save_figure

__all__ = ["render_chunks", "render_tree"]


def _colours(n: int) -> np.ndarray:
    """One distinct colour per chunk: qualitative palettes up to 20, evenly spaced hues beyond."""
    if n <= 20:
        cmap = plt.get_cmap("tab10" if n <= 10 else "tab20")
        return np.array([cmap(i) for i in range(n)])
    cmap = plt.get_cmap("turbo")
    return np.array([cmap(x) for x in np.linspace(0.05, 0.95, n)])


def render_chunks(plan: ChunkPlan, path: str | Path,
                  views: tuple[tuple[float, float], ...] = ((30, -60), (60, 30))) -> Path:
    """Draw every chunk in its own colour, from a couple of viewpoints, into a PNG."""
    colours = _colours(len(plan.chunks))
    lo = np.min([c.mesh.bounds[0] for c in plan.chunks], axis=0)
    hi = np.max([c.mesh.bounds[1] for c in plan.chunks], axis=0)
    centre, radius = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo))
    fig = plt.figure(figsize=(6 * len(views), 6.4))
    light = np.array([0.3, -0.4, 0.85]) / np.linalg.norm([0.3, -0.4, 0.85])
    for k, (elev, azim) in enumerate(views):
        ax = fig.add_subplot(1, len(views), k + 1, projection="3d")
        for c, col in zip(plan.chunks, colours):
            tris = c.mesh.triangles
            shade = 0.55 + 0.45 * np.clip(c.mesh.face_normals @ light, 0, 1)
            fc = np.clip(col[None, :3] * shade[:, None], 0, 1)
            ax.add_collection3d(Poly3DCollection(tris, facecolors=fc, edgecolors="none", linewidths=0))
        ax.set_xlim(centre[0] - radius, centre[0] + radius)
        ax.set_ylim(centre[1] - radius, centre[1] + radius)
        ax.set_zlim(lo[2], lo[2] + 2 * radius)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=elev, azim=azim)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.set_title(f"view elev {elev:g}, azim {azim:g}")
    handles = [
        plt.Rectangle((0, 0), 1, 1, color=col[:3])
        for col in colours
    ]
    labels = [f"#{c.order} chunk {c.id}: {c.volume_m3 / 1e-3:.2f} L, UAV {c.uav}" for c in plan.chunks]
    fig.legend(handles, labels, loc="lower center", ncol=min(4, len(labels)), fontsize=8)
    fig.suptitle(f"{len(plan.chunks)} chunks, CV {plan.cv:.2g}, mesh {plan.mesh_volume_m3 / 1e-3:.2f} L")
    return save_figure(fig, path, dpi=110, rect=(0, 0.08 + 0.03 * (len(labels) // 4), 1, 0.95))


def _layout(node: BSPNode, depth: int, xs: list[float], pos: dict[int, tuple[float, float]]) -> float:
    if node.is_leaf:
        x = float(len(xs))
        xs.append(x)
    else:
        kids = [_layout(c, depth + 1, xs, pos) for c in (*node.negative, *node.positive)]
        x = float(np.mean(kids))
    pos[id(node)] = (x, -depth)
    return x


def render_tree(plan: ChunkPlan, path: str | Path) -> Path:
    """Draw the BSP tree: cut planes as inner nodes (negative side left), chunks as coloured leaves."""
    pos: dict[int, tuple[float, float]] = {}
    _layout(plan.tree, 0, [], pos)
    colours = {c.id: col for c, col in zip(plan.chunks, _colours(len(plan.chunks)))}
    volume = {c.id: c.volume_m3 for c in plan.chunks}
    width = max(6.0, 1.3 * len(plan.chunks))
    depth = -min(y for _, y in pos.values())
    fig, ax = plt.subplots(figsize=(width, 1.4 * depth + 2))

    def draw(node: BSPNode) -> None:
        x, y = pos[id(node)]
        for side, kids in (("-", node.negative), ("+", node.positive)):
            for c in kids:
                cx, cy = pos[id(c)]
                ax.plot([x, cx], [y, cy], color="0.5", lw=1, zorder=1)
                ax.text((x + cx) / 2, (y + cy) / 2, side, fontsize=9, color="0.3", ha="center")
                draw(c)
        if node.is_leaf:
            ax.scatter([x], [y], s=900, color=colours[node.chunk_id][:3], zorder=2)
            ax.text(x, y, f"{node.chunk_id}\n{volume[node.chunk_id] / 1e-3:.2f} L", ha="center", va="center",
                    fontsize=7, zorder=3)
        else:
            n = node.plane.n  # type: ignore[union-attr]
            tilt = np.degrees(np.arccos(np.clip(n[2], -1, 1)))
            az = np.degrees(np.arctan2(n[1], n[0]))
            label = f"cut\ntilt {tilt:.0f} deg\naz {az:.0f} deg\nd={node.plane.offset:.3f} m"  # type: ignore[union-attr]
            ax.text(x, y, label, ha="center", va="center", fontsize=7, zorder=3,
                    bbox={"boxstyle": "round", "fc": "white", "ec": "0.4"})

    draw(plan.tree)
    ax.set_axis_off()
    ax.set_title("BSP tree (negative side left, print order = leaves left to right)")
    xs = [p[0] for p in pos.values()]
    ax.set_xlim(min(xs) - 0.8, max(xs) + 0.8)
    ax.set_ylim(-depth - 0.6, 0.6)
    return save_figure(fig, path, dpi=110)
