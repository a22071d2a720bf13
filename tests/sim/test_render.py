"""Rendering picks its GL backend where it starts, never at import."""

import os
import subprocess
import sys


def _run(code: str, env: dict) -> str:
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return out.stdout.strip()


def test_import_leaves_mujoco_gl_alone() -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    code = ("import os, aerial_print_env.sim, aerial_print_env.sim.world, aerial_print_env.envs;"
            "print(os.environ.get('MUJOCO_GL', 'unset'))")
    assert _run(code, env) == "unset"


def test_rendering_start_picks_egl_only_when_unset() -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    code = ("import os, mujoco; from aerial_print_env.sim.render import ensure_offscreen_gl;"
            "ensure_offscreen_gl(); from mujoco.rendering.classic import gl_context;"
            "print(os.environ['MUJOCO_GL'], gl_context.GLContext.__module__)")
    assert _run(code, env) == "egl mujoco.egl"
    code = ("import os; from aerial_print_env.sim.render import ensure_offscreen_gl;"
            "ensure_offscreen_gl(); print(os.environ['MUJOCO_GL'])")
    assert _run(code, {**env, "MUJOCO_GL": "osmesa"}) == "osmesa"
