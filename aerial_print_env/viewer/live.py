"""The live view of a running simulator (the environments' ``render_mode="human"``).

The same scene as ``aerial-print view`` (chunks in their colours, the UAVs with their arms, the beads
by chunk) fed from a :class:`~aerial_print_env.sim.world.FleetSim` instead of files: each
:meth:`LiveView.update` moves the UAVs and sends the beads laid since the last update as one more
point cloud, so a call costs what is new, not the whole print. Updates come at most ``max_hz`` times
per wall-clock second (the simulator runs faster than a browser draws).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..sim.deposition import chunk_colors
from .app import address, check_port, require_viser
from .scene import Fleet


class LiveView:
    """A viser server showing ``sim`` as it runs, with the chunk ``meshes`` (id -> trimesh) faint behind
    (served on ``host:port``, the address printed)."""

    def __init__(self, sim: Any, meshes: dict | None = None, host: str = "127.0.0.1", port: int = 8080,
                 max_hz: float = 20.0) -> None:
        viser = require_viser()
        check_port(host, port)
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.sim, self.period, self.last = sim, 1.0 / max_hz, -np.inf
        scene = self.server.scene
        scene.set_up_direction("+z")
        for cid, mesh in (meshes or {}).items():
            rgb = tuple(int(x) for x in chunk_colors(np.array([cid]))[0])
            scene.add_mesh_simple(f"/chunks/chunk_{cid}", np.asarray(mesh.vertices, np.float32),
                                  np.asarray(mesh.faces, np.uint32), color=rgb, opacity=0.25)
        fleet = sim.config.fleet
        self.fleet = Fleet(self.server, sim.n, fleet.uav.rotor_arm, fleet.uav.rotor_radius)
        self.sent, self.batches = 0, 0
        self.status = self.server.gui.add_markdown("")
        print(f"live view at {address(self.server)}")

    def update(self, force: bool = False) -> None:
        """Show the simulator's present state (skipped when the last update is too recent)."""
        now = time.perf_counter()
        if not force and now - self.last < self.period:
            return
        self.last = now
        sim = self.sim
        self.fleet.set(sim.pos, sim.quat, sim.nozzle)
        dep = sim.deposition
        n = dep.count
        if n < self.sent:  # a new episode
            self.clear()
        if n > self.sent:
            self.server.scene.add_point_cloud(f"/beads/live_{self.batches}", dep.centre[self.sent:n].astype(np.float32),
                                              chunk_colors(dep.chunk[self.sent:n]), point_size=sim.bead_width,
                                              point_shape="circle", precision="float32")
            self.sent, self.batches = n, self.batches + 1
        self.status.content = f"t = {sim.time:.1f} s, {n} beads"

    def attach(self, sim: Any) -> None:
        """Show another simulator from now on (the single-UAV env keeps one per chunk)."""
        if sim is self.sim:
            return
        self.clear()
        self.sim = sim
        if sim.n != self.fleet.n:
            for i in range(self.fleet.n):
                self.server.scene.remove_by_name(f"/fleet/uav_{i}")
                self.server.scene.remove_by_name(f"/fleet/arm_{i}")
            fleet = sim.config.fleet
            self.fleet = Fleet(self.server, sim.n, fleet.uav.rotor_arm, fleet.uav.rotor_radius)

    def clear(self) -> None:
        """Remove the beads shown so far."""
        for k in range(self.batches):
            self.server.scene.remove_by_name(f"/beads/live_{k}")
        self.sent, self.batches = 0, 0

    def close(self) -> None:
        """Stop the server."""
        self.server.stop()
