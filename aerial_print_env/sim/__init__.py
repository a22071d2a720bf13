"""sim stage: the MuJoCo fleet world, deposition, disturbances, failure events, metrics, rendering.

Importing it has no side effect: the offscreen GL backend is chosen where rendering starts
(:func:`aerial_print_env.sim.render.ensure_offscreen_gl`).
"""
