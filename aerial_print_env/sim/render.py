"""Offscreen frames of the fleet world: UAVs and arms from MuJoCo, beads as scene spheres by chunk.

MuJoCo renders offscreen through EGL (``MUJOCO_GL=egl``, GPU or Mesa's software rasteriser) or
OSMesa (``MUJOCO_GL=osmesa``); when rendering starts without a display and with ``MUJOCO_GL`` unset,
:func:`ensure_offscreen_gl` picks ``egl``. Beads are not
MuJoCo bodies: they are added to the scene as user geoms (``mjv_initGeom``), at most
``max_beads`` of them (evenly thinned, drawn larger when thinned so the part still looks solid).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from .deposition import chunk_colors

if TYPE_CHECKING:
    from .world import FleetSim


def ensure_offscreen_gl() -> None:
    """Use EGL for MuJoCo's offscreen contexts when no display is there and ``MUJOCO_GL`` is unset.

    MuJoCo reads ``MUJOCO_GL`` when it is imported, which may have happened long before the first
    frame; so the context class it picked (GLFW, which needs a display) is replaced by EGL's too.
    """
    if os.environ.get("MUJOCO_GL") or os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return
    os.environ["MUJOCO_GL"] = "egl"
    from mujoco.egl import GLContext
    from mujoco.rendering.classic import gl_context

    gl_context.GLContext = GLContext


def default_camera(sim: "FleetSim") -> dict:
    """A three-quarter view that frames the pads and the part."""
    pads = np.asarray(sim.graph.pads, float)
    centre = np.array([0.0, 0.0, 0.3])
    span = float(np.max(np.linalg.norm(pads[:, :2], axis=1), initial=1.0)) + 1.0
    return {"lookat": centre, "distance": 2.4 * span, "azimuth": 135.0, "elevation": -30.0}


def add_beads(scene: object, centre: np.ndarray, chunk: np.ndarray, radius: float, max_beads: int) -> None:
    """Append bead spheres to an ``MjvScene`` (as many as fit)."""
    import mujoco

    m = len(centre)
    if m == 0:
        return
    room = scene.maxgeom - scene.ngeom
    keep = min(m, max_beads, room)
    if keep <= 0:
        return
    idx = np.linspace(0, m - 1, keep).astype(np.int64) if keep < m else np.arange(m)
    r = radius * (m / keep) ** (1.0 / 3.0) if keep < m else radius
    rgba = np.concatenate([chunk_colors(chunk[idx]) / 255.0, np.ones((keep, 1))], axis=1).astype(np.float32)
    size = np.array([r, r, r])
    eye = np.eye(3).ravel()
    for j, i in enumerate(idx):
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_SPHERE, size, centre[i], eye, rgba[j])
        scene.ngeom += 1


def render_frame(sim: "FleetSim", width: int, height: int, camera: dict | None, max_beads: int) -> np.ndarray:
    """Render the current state of ``sim`` as an RGB array (H, W, 3) uint8."""
    import mujoco

    r = sim.renderer
    if r is None or r.width != width or r.height != height:
        if r is not None:
            r.close()
        ensure_offscreen_gl()
        model = sim.model
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        r = mujoco.Renderer(model, height=height, width=width, max_geom=max_beads + 2000)
        sim.renderer = r
    cam = mujoco.MjvCamera()
    spec = {**default_camera(sim), **(camera or {})}
    cam.lookat[:] = spec["lookat"]
    cam.distance, cam.azimuth, cam.elevation = spec["distance"], spec["azimuth"], spec["elevation"]
    opt = mujoco.MjvOption()
    opt.geomgroup[:] = 1
    r.update_scene(sim.data, camera=cam, scene_option=opt)
    dep = sim.deposition
    bead_r = 0.5 * sim.bead_width
    add_beads(r.scene, dep.centre, dep.chunk, bead_r, max_beads)
    return r.render().copy()
