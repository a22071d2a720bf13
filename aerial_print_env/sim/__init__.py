"""sim stage: the MuJoCo fleet world, deposition, disturbances, failure events, metrics, rendering.

On a machine without a display, offscreen rendering needs EGL or OSMesa, and MuJoCo picks its GL
backend when it is first imported: so unless ``MUJOCO_GL`` is set already, this package sets it
to ``egl`` before anything of ours imports MuJoCo.
"""

import os

if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")
