"""The viser scene of a run and its controls: chunks, cut planes, toolpath layers, the fleet, the beads.

Scene graph (names the browser test looks for):

- ``/chunks/chunk_<id>``: each chunk's mesh in its ``chunks.png`` colour; with a time slider
  (schedule or fleet print) done chunks are faint, the chunk being printed bright, waiting chunks grey;
- ``/planes/plane_<k>``: the cut planes, hidden until "cut planes" is ticked;
- ``/toolpath/extrusion`` and ``/toolpath/travel``: one G-code layer (the "layer" slider, the
  "chunk" dropdown), extrusion in the chunk's colour, travel thin and grey;
- ``/fleet/uav_<i>`` (body and rotors) and ``/fleet/arm_<i>`` (body to nozzle): the recorded
  poses at the time slider's moment;
- ``/beads/bin_<k>`` and ``/beads/current``: the beads laid by then, in time bins (a slider move
  toggles whole bins and resends only the partly laid one), coloured by deviation (colour bar in the
  panel) or chunk; ``/beads/unsupported``: unsupported beads marked as red diamonds.

A click in the scene picks the bead nearest the click's ray and shows its chunk, UAV, time and
deviation in the panel (and a marker, ``/pick``).
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np

from ..sim.deposition import chunk_colors
from .run import RunData

BIN_BEADS = 4000  # beads per time bin
GREY = (170, 170, 170)
UNSUPPORTED = (230, 30, 30)
DEVIATION_CMAP = "viridis"


def deviation_colors(dev_mm: np.ndarray, vmax: float) -> np.ndarray:
    """RGB (uint8) of deviations on :data:`DEVIATION_CMAP` from 0 to ``vmax`` mm (NaN: grey)."""
    from matplotlib import colormaps

    x = np.clip(np.nan_to_num(dev_mm, nan=0.0) / max(vmax, 1e-9), 0.0, 1.0)
    rgb = (colormaps[DEVIATION_CMAP](x)[:, :3] * 255).astype(np.uint8)
    rgb[~np.isfinite(dev_mm)] = GREY
    return rgb


def colorbar_html(vmax: float, steps: int = 6) -> str:
    """A horizontal colour bar (HTML, CSS gradient) for :func:`deviation_colors`."""
    stops = deviation_colors(np.linspace(0, vmax, 11), vmax)
    grad = ", ".join(f"rgb({r},{g},{b})" for r, g, b in stops)
    ticks = "".join(f"<span>{v:.2g}</span>" for v in np.linspace(0, vmax, steps))
    return (f'<div id="colorbar" style="font-size:0.75em;padding:0 0.5em">bead deviation (mm)'
            f'<div style="height:12px;background:linear-gradient(to right, {grad})"></div>'
            f'<div style="display:flex;justify-content:space-between">{ticks}</div></div>')


def quad(point: np.ndarray, normal: np.ndarray, half: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of a square of half-size ``half`` through ``point`` normal to ``normal``."""
    n = normal / np.linalg.norm(normal)
    a = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    v = np.array([point + half * (sa * a + sb * b) for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
    return v, np.array([[0, 1, 2], [0, 2, 3]])


class Fleet:
    """The UAV nodes: a frame per UAV with a body and four rotors, and the arm as a line to the nozzle."""

    def __init__(self, server: Any, n: int, rotor_arm: float, rotor_radius: float) -> None:
        self.server, self.n = server, n
        self.frames, self.arms = [], []
        colors = chunk_colors(np.arange(n) + 10)
        for i in range(n):
            f = server.scene.add_frame(f"/fleet/uav_{i}", show_axes=False)
            c = tuple(int(x) for x in colors[i])
            server.scene.add_box(f"/fleet/uav_{i}/body", dimensions=(0.8 * rotor_arm, 0.8 * rotor_arm, 0.08),
                                 color=c, cast_shadow=False)
            for j in range(4):
                ang = np.pi / 4 + j * np.pi / 2
                server.scene.add_cylinder(f"/fleet/uav_{i}/rotor_{j}", radius=rotor_radius, height=0.01,
                                          color=(60, 60, 60), opacity=0.6, cast_shadow=False,
                                          position=(rotor_arm * np.cos(ang), rotor_arm * np.sin(ang), 0.04))
            self.frames.append(f)
            self.arms.append(server.scene.add_line_segments(f"/fleet/arm_{i}", np.zeros((1, 2, 3), np.float32),
                                                            colors=c, thickness=0.012))

    def set(self, position: np.ndarray, quaternion: np.ndarray, nozzle: np.ndarray) -> None:
        """Move every UAV to ``position`` (N, 3) with ``quaternion`` (N, 4, w x y z), arms to ``nozzle``."""
        with self.server.atomic():
            for i in range(self.n):
                self.frames[i].position = tuple(float(x) for x in position[i])
                q = np.asarray(quaternion[i], float)
                self.frames[i].wxyz = tuple(q / (np.linalg.norm(q) or 1.0))
                self.arms[i].points = np.array([[position[i], nozzle[i]]], np.float32)


class Beads:
    """Bead point clouds in time bins (see the module docstring)."""

    def __init__(self, server: Any, beads: dict[str, np.ndarray], size: float) -> None:
        self.server, self.b, self.size = server, beads, size
        self.m = len(beads["time"])
        dev = beads["deviation_mm"]
        self.has_deviation = bool(np.isfinite(dev).any())
        self.vmax = float(max(1.0, np.nanpercentile(dev, 99))) if self.has_deviation else 1.0
        self.mode = "deviation" if self.has_deviation else "chunk"
        self.bins: list[Any] = []
        self.current: Any = None
        self.unsupported: Any = None
        self.shown = -1
        self.build()

    def colors(self) -> np.ndarray:
        if self.mode == "deviation":
            return deviation_colors(self.b["deviation_mm"], self.vmax)
        return chunk_colors(self.b["chunk"])

    def build(self) -> None:
        """(Re)create the bins in the current colour mode, all hidden."""
        for h in self.bins:
            h.remove()
        self.rgb = self.colors()
        c = self.b["centre"].astype(np.float32)
        self.bins = [self.server.scene.add_point_cloud(f"/beads/bin_{k}", c[s:s + BIN_BEADS], self.rgb[s:s + BIN_BEADS],
                                                       point_size=self.size, point_shape="circle",
                                                       precision="float32", visible=False)
                     for k, s in enumerate(range(0, self.m, BIN_BEADS))]
        self.current = self.server.scene.add_point_cloud("/beads/current", c[:1], self.rgb[:1], point_size=self.size,
                                                         point_shape="circle", precision="float32", visible=False)
        self.unsupported = self.server.scene.add_point_cloud(
            "/beads/unsupported", c[:1], UNSUPPORTED, point_size=2.0 * self.size, point_shape="diamond",
            precision="float32", visible=False)
        self.shown = -1

    def laid(self, t: float) -> int:
        """How many beads are laid by time ``t``."""
        return int(np.searchsorted(self.b["time"], t, side="right"))

    def set_time(self, t: float) -> None:
        """Show the beads laid by ``t``."""
        n = self.laid(t)
        if n == self.shown:
            return
        full = n // BIN_BEADS
        c = self.b["centre"].astype(np.float32)
        with self.server.atomic():
            for k, h in enumerate(self.bins):
                vis = k < full
                if h.visible != vis:
                    h.visible = vis
            lo = full * BIN_BEADS
            if n > lo:
                self.current.points, self.current.colors = c[lo:n], self.rgb[lo:n]
            self.current.visible = n > lo
            bad = np.flatnonzero(self.b["unsupported"][:n])
            if len(bad):
                self.unsupported.points = c[bad]
            self.unsupported.visible = len(bad) > 0
        self.shown = n

    def pick(self, origin: np.ndarray, direction: np.ndarray, t: float, radius: float) -> int | None:
        """The laid bead nearest the ray (within ``radius`` of it, the nearest to the eye first), or None."""
        n = self.laid(t)
        if n == 0:
            return None
        d = direction / np.linalg.norm(direction)
        rel = self.b["centre"][:n] - origin
        along = rel @ d
        perp = np.linalg.norm(rel - along[:, None] * d, axis=1)
        ok = (along > 0) & (perp <= radius)
        if not ok.any():
            return None
        cand = np.flatnonzero(ok)
        return int(cand[np.argmin(along[cand])])


class PrintView:
    """The scene and the panel for one :class:`~aerial_print_env.viewer.run.RunData`."""

    def __init__(self, server: Any, run: RunData) -> None:
        self.server, self.run = server, run
        self.lock = threading.Lock()
        self.time = 0.0
        scene, gui = server.scene, server.gui
        scene.set_up_direction("+z")
        lo, hi = run.bounds()
        self.size = float(np.max(hi - lo)) or 1.0
        plo, phi = run.bounds(fleet=False)
        part = max(float(np.max(phi - plo)), 0.2)
        centre = (plo + phi) / 2
        scene.add_grid("/ground", width=self.size + 1.0, height=self.size + 1.0, cell_size=0.1 if part < 1 else 0.5,
                       position=(float((lo[0] + hi[0]) / 2), float((lo[1] + hi[1]) / 2), 0.0))
        gui.add_markdown(f"**{run.root.name}**" + (f" (fleet print `{run.print_dir.name}`)" if run.print_dir else ""))
        self.chunk_rgb = {cid: tuple(int(x) for x in chunk_colors(np.array([cid]))[0]) for cid in run.chunks}
        self.chunk_nodes = {
            cid: scene.add_mesh_simple(f"/chunks/chunk_{cid}", np.asarray(m.vertices, np.float32),
                                       np.asarray(m.faces, np.uint32), color=self.chunk_rgb[cid], opacity=0.85)
            for cid, m in run.chunks.items()}
        if self.chunk_nodes:
            show = gui.add_checkbox("chunks", True)
            show.on_update(lambda _: self._set_visible("/chunks", show.value))
        self.plane_nodes = []
        for k, (p, n) in enumerate(run.planes):
            off = float(n @ (centre - p))
            v, f = quad(p + off * n, n, 0.6 * self.size)
            self.plane_nodes.append(scene.add_mesh_simple(
                f"/planes/plane_{k}", v.astype(np.float32), f.astype(np.uint32), color=(255, 200, 60), opacity=0.3,
                side="double", visible=False))
        if self.plane_nodes:
            planes = gui.add_checkbox("cut planes", False)
            planes.on_update(lambda _: [setattr(h, "visible", planes.value) for h in self.plane_nodes])
        self._toolpath_controls()
        self.fleet: Fleet | None = None
        if run.poses is not None and run.poses.n_uavs:
            self.fleet = Fleet(server, run.poses.n_uavs, run.poses.rotor_arm, run.poses.rotor_radius)
        self.beads: Beads | None = None
        self.info = None
        if run.beads is not None and len(run.beads["time"]):
            width = run.poses.bead_width if run.poses is not None else 0.01
            self.beads = Beads(server, run.beads, size=max(width, 0.002))
            self.bar = gui.add_html(colorbar_html(self.beads.vmax), visible=self.beads.mode == "deviation")
            modes = ("deviation", "chunk") if self.beads.has_deviation else ("chunk",)
            mode = gui.add_dropdown("bead colour", modes, initial_value=self.beads.mode)
            mode.on_update(lambda _: self._set_bead_mode(mode.value))
            self.info = gui.add_markdown("click a bead to see its chunk, UAV, time and deviation")
            scene.on_click()(self._on_click)
        end = run.end_time
        self.slider = None
        if end > 0 and (self.fleet or self.beads or run.schedule is not None):
            self.slider = gui.add_slider("time (s)", 0.0, float(np.ceil(end)), max(round(end / 500, 1), 0.1),
                                         float(np.ceil(end)))
            self.slider.on_update(lambda _: self.set_time(self.slider.value))
            self.status = gui.add_markdown("")
        self.set_time(float(np.ceil(end)) if self.slider else 0.0)
        dist = 2.2 * part + 0.5
        server.initial_camera.position = tuple(centre + np.array([dist, -dist, 1.3 * dist]))
        server.initial_camera.look_at = tuple(centre)

    def _set_visible(self, prefix: str, value: bool) -> None:
        for cid, h in self.chunk_nodes.items():
            h.visible = value

    # -- toolpaths ---------------------------------------------------------------------------
    def _toolpath_controls(self) -> None:
        tps = self.run.toolpaths
        self.tp_ext = self.tp_travel = None
        if not tps:
            return
        gui = self.server.gui
        top = max(int(tp.layer.max()) for tp in tps.values() if len(tp))
        opts = ("all",) + tuple(str(c) for c in sorted(tps))
        self.tp_chunk = gui.add_dropdown("toolpath chunk", opts, initial_value="all")
        self.tp_layer = gui.add_slider("layer", 0, max(top, 1), 1, 0)
        self.tp_show = gui.add_checkbox("toolpaths", True)
        for h in (self.tp_chunk, self.tp_layer, self.tp_show):
            h.on_update(lambda _: self.show_layer())
        self.show_layer()

    def show_layer(self) -> None:
        """Draw the selected layer of the selected chunks (extrusion and travel as two nodes)."""
        layer, which = int(self.tp_layer.value), self.tp_chunk.value
        ext, ext_c, trav = [], [], []
        for cid, tp in sorted(self.run.toolpaths.items()):
            if which != "all" and str(cid) != which:
                continue
            sel = tp.layer == layer
            seg = np.stack([tp.start[sel], tp.end[sel]], axis=1)
            e = tp.extruding[sel]
            ext.append(seg[e])
            ext_c.append(np.repeat(chunk_colors(np.array([cid])), int(e.sum()), axis=0))
            trav.append(seg[~e])
        ext_a = np.concatenate(ext) if ext else np.zeros((0, 2, 3))
        trav_a = np.concatenate(trav) if trav else np.zeros((0, 2, 3))
        show = bool(self.tp_show.value)
        scene = self.server.scene
        if len(ext_a) == 0:  # an empty node still marks the layer in the scene graph
            ext_a, ext_c = np.zeros((1, 2, 3)), [np.zeros((1, 3), np.uint8)]
        cols = np.concatenate(ext_c)
        self.tp_ext = scene.add_line_segments("/toolpath/extrusion", ext_a.astype(np.float32),
                                              colors=np.repeat(cols[:, None, :], 2, axis=1), thickness=0.004,
                                              visible=show)
        if len(trav_a) == 0:
            trav_a = np.zeros((1, 2, 3))
        self.tp_travel = scene.add_line_segments("/toolpath/travel", trav_a.astype(np.float32), colors=GREY,
                                                 thickness=0.0015, visible=show)

    # -- time --------------------------------------------------------------------------------
    def set_time(self, t: float) -> None:
        """Show the moment ``t`` (s): chunk states, UAV poses, the beads laid by then."""
        with self.lock:
            self.time = t
            states = self.run.chunk_state(t) if (self.run.poses is not None or self.run.schedule is not None) \
                else {}
            with self.server.atomic():
                for cid, h in self.chunk_nodes.items():
                    s = states.get(cid, "done")
                    h.color = self.chunk_rgb[cid] if s != "waiting" else GREY
                    h.opacity = {"done": 0.35, "printing": 0.9, "waiting": 0.15}[s] if states else 0.85
            p = self.run.poses
            if self.fleet is not None and p is not None and len(p.time):
                i = p.index_at(t)
                self.fleet.set(p.position[i], p.quaternion[i], p.nozzle[i])
            if self.beads is not None:
                self.beads.set_time(t)
            if self.slider is not None and states:
                count = {k: sum(v == k for v in states.values()) for k in ("done", "printing", "waiting")}
                laid = self.beads.laid(t) if self.beads else 0
                self.status.content = (f"t = {t:.1f} s: {count['done']} chunks done, {count['printing']} printing,"
                                       f" {count['waiting']} waiting; {laid} beads")

    def _set_bead_mode(self, mode: str) -> None:
        with self.lock:
            self.beads.mode = mode
            self.beads.build()
            self.bar.visible = mode == "deviation"
        self.set_time(self.time)

    def _on_click(self, event: Any) -> None:
        if self.beads is None:
            return
        radius = max(3.0 * self.beads.size, 0.01 * self.size)
        i = self.beads.pick(np.asarray(event.ray_origin), np.asarray(event.ray_direction), self.time, radius)
        self.info.content = "no bead under the click" if i is None else self.describe(i)
        if i is not None:
            self.server.scene.add_icosphere("/pick", radius=1.5 * self.beads.size, color=(255, 0, 255),
                                            position=tuple(float(x) for x in self.beads.b["centre"][i]))

    def describe(self, i: int) -> str:
        """The panel text for bead ``i`` (index in time order)."""
        b = self.beads.b
        dev = b["deviation_mm"][i]
        return (f"**bead {int(b['index'][i])}**: chunk {int(b['chunk'][i])}, UAV {int(b['uav'][i])},"
                f" t = {b['time'][i]:.2f} s, deviation " + (f"{dev:.2f} mm" if np.isfinite(dev) else "unknown")
                + (", **unsupported**" if b["unsupported"][i] else ""))
