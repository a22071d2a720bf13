"""Pictures of a task graph: the rests-on DAG layered by depth, and the fleet's Gantt chart."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import networkx as nx
from matplotlib.patches import Patch

from .taskgraph import Schedule, TaskGraph
from ..figures import save_figure


def _uav_colour(q: int, n: int):  # noqa: ANN202
    cmap = plt.get_cmap("tab10" if n <= 10 else "tab20")
    return cmap(q % cmap.N)


def render_taskgraph(tg: TaskGraph, path: str | Path) -> Path:
    """Draw the DAG (``taskgraph.png``): one column per depth, nodes coloured by their UAV, chunks
    that stand on the ground boxed; edges are bent so that those skipping a column show."""
    g = tg.graph()
    depth: dict[int, int] = {}
    for cid in nx.topological_sort(g):
        depth[cid] = max((depth[p] + 1 for p in g.predecessors(cid)), default=0)
    nx.set_node_attributes(g, depth, "layer")
    pos = nx.multipartite_layout(g, subset_key="layer", align="vertical")
    layers = max(depth.values()) + 1
    tallest = max(list(depth.values()).count(d) for d in set(depth.values()))
    fig, ax = plt.subplots(figsize=(min(16.0, 3.0 + 1.2 * layers), min(12.0, max(2.6, 1.0 + 0.7 * tallest))))
    size = 520 if len(g) <= 20 else 300
    uav = tg.assignment
    colours = [_uav_colour(uav[c], tg.n_uavs) for c in g.nodes]
    nx.draw_networkx_edges(g, pos, ax=ax, arrows=True, arrowsize=10, edge_color="0.5", node_size=size, width=0.7,
                           connectionstyle="arc3,rad=0.18")
    nx.draw_networkx_nodes(g, pos, ax=ax, node_color=colours, node_size=size, edgecolors="k")
    ground = [c for c in g.nodes if tg.task(c).ground]
    nx.draw_networkx_nodes(g, pos, nodelist=ground, ax=ax, node_color="none", node_size=size * 1.4,
                           edgecolors="k", node_shape="s", linewidths=1.0)
    nx.draw_networkx_labels(g, pos, ax=ax, font_size=7 if len(g) > 20 else 8)
    used = sorted(set(uav.values()))
    if len(used) <= 12:
        handles = [Patch(color=_uav_colour(q, tg.n_uavs), label=f"UAV {q}") for q in used]
        handles.append(Patch(facecolor="none", edgecolor="k", label="stands on the ground"))
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    note = f"colour: UAV ({len(used)} UAVs print), box: stands on the ground" if len(used) > 12 else ""
    ax.set_title(f"rests-on DAG: {len(g)} chunks, {g.number_of_edges()} edges, {layers} layers by depth"
                 + (f"\n{note}" if note else ""), fontsize=10)
    xs, ys = [xy[0] for xy in pos.values()], [xy[1] for xy in pos.values()]
    ax.set_xlim(min(xs) - 0.08, max(xs) + 0.08)
    span = max(max(ys) - min(ys), 0.4)
    ax.set_ylim(min(ys) - 0.3 * span, max(ys) + 0.12 * span)  # room below for the bent edges
    ax.axis("off")
    fig.subplots_adjust(left=0.02, right=0.86 if len(used) <= 12 else 0.98, top=0.88, bottom=0.02)
    return save_figure(fig, path, dpi=130, layout=False)


def _bar(ax, row: float, s, colour, unit: float, height: float = 0.6) -> None:  # noqa: ANN001
    """One job: hatched transits either side of the print bar, labelled by chunk id."""
    for lo, hi in ((s.depart_s, s.start_s), (s.end_s, s.return_s)):
        ax.barh(row, (hi - lo) / unit, left=lo / unit, height=height, color="0.85", hatch="///",
                edgecolor="0.6", linewidth=0.3)
    ax.barh(row, (s.end_s - s.start_s) / unit, left=s.start_s / unit, height=height, color=colour,
            edgecolor="k", linewidth=0.5)
    ax.text((s.start_s + s.end_s) / 2 / unit, row, str(s.chunk_id), ha="center", va="center", fontsize=6)


def _running(sch: Schedule) -> tuple[list[float], list[int]]:
    """Step function: how many chunks are printing from each event time on."""
    events = sorted([(s.start_s, 1) for s in sch.slots] + [(s.end_s, -1) for s in sch.slots],
                    key=lambda e: (e[0], e[1]))
    times, counts, now = [0.0], [0], 0
    for t, d in events:
        now += d
        if t - times[-1] <= 1e-6 * max(1.0, t):  # a print ending as the next starts: one step
            counts[-1] = now
        else:
            times.append(t)
            counts.append(now)
    return times, counts


def render_gantt(tg: TaskGraph, path: str | Path) -> Path:
    """Draw ``gantt.png``: one row per UAV that prints (bars labelled by chunk, transits hatched),
    the number of chunks printing at once, and the paper's sequential schedule (one chunk at a time,
    so one row) on the same time axis."""
    span = max(tg.makespan_s, tg.sequential_makespan_s)
    unit, label = (3600.0, "h") if span > 3 * 3600 else (60.0, "min") if span > 180 else (1.0, "s")
    by_uav = tg.schedule.by_uav()
    active = sorted(by_uav, key=lambda q: (by_uav[q][0].start_s, q))
    row_h = 0.32 if len(active) <= 16 else 0.2
    fig, (ax, axc, axs) = plt.subplots(
        3, 1, sharex=True, figsize=(11, 2.4 + row_h * len(active) + 1.6),
        gridspec_kw={"height_ratios": [max(2.0, row_h * len(active)), 0.7, 0.5]})
    for row, q in enumerate(active):
        for s in by_uav[q]:
            _bar(ax, row, s, _uav_colour(q, tg.n_uavs), unit)
    ax.set_yticks(range(len(active)))
    ax.set_yticklabels([f"UAV {q}" for q in active], fontsize=6 if len(active) > 16 else 8)
    ax.set_ylim(len(active) - 0.5, -0.5)
    lb = tg.lower_bound_s / unit
    ax.axvline(tg.makespan_s / unit, color="r", lw=1)
    ax.axvline(lb, color="g", ls="--", lw=1)
    idle = tg.n_uavs - len(active)
    ax.set_title(f"{tg.mode}: makespan {tg.makespan_s / unit:.2f} {label} (red), lower bound {lb:.2f} {label}"
                 f" (green), separation {tg.separation.distance:.2f} m"
                 + (f"; {idle} idle UAV(s) not shown" if idle else ""), fontsize=9)
    ax.grid(axis="x", alpha=0.3)
    times, counts = _running(tg.schedule)
    axc.step([t / unit for t in times], counts, where="post", color="k", lw=1)
    axc.set_ylabel("printing\nat once", fontsize=7)
    axc.set_ylim(0, max(counts) + 0.5)
    axc.yaxis.get_major_locator().set_params(integer=True)
    axc.grid(axis="x", alpha=0.3)
    for s in tg.sequential.slots:
        _bar(axs, 0, s, _uav_colour(s.uav, tg.n_uavs), unit, height=0.7)
    axs.axvline(tg.sequential_makespan_s / unit, color="r", lw=1)
    axs.set_yticks([0])
    axs.set_yticklabels(["fleet"], fontsize=8)
    axs.set_ylim(0.6, -0.6)
    axs.set_title(f"sequential (the paper: in-order, one chunk at a time): makespan"
                  f" {tg.sequential_makespan_s / unit:.2f} {label}, {tg.sequential_makespan_s / tg.makespan_s:.2f}x"
                  f" the {tg.mode} one", fontsize=9)
    axs.set_xlabel(f"time [{label}]")
    fig.legend(handles=[Patch(facecolor="0.85", hatch="///", edgecolor="0.6", label="transit pad <-> chunk"),
                        Patch(color=_uav_colour(0, tg.n_uavs),
                              label="printing (bar labelled by chunk id, colour: UAV)")],
               loc="lower center", ncol=2, fontsize=8, frameon=False)
    return save_figure(fig, path, dpi=130, rect=(0, 0.03, 1, 1))
