"""The observation's one declared layout: the kernel, the structure and the README agree."""

import subprocess
import sys
from pathlib import Path

import numpy as np

from aerial_print_env.config.env import EnvConfig
from aerial_print_env.envs.observation import BASE_WIDTH, observation_block, observation_structure
from aerial_print_env.sim import references as R

ROOT = Path(__file__).resolve().parents[2]


def test_kernel_writes_each_field_where_the_layout_says() -> None:
    """With R = I every field is a plain difference, so each slice of the structure can be checked."""
    rng = np.random.default_rng(0)
    n, L = 3, 2
    cfg = EnvConfig(lookahead_points=L)
    nozzle, pos, vel, omega, ahead = (rng.normal(size=s) for s in ((n, 3), (n, 3), (n, 3), (n, 3), (n, L, 3)))
    rot = np.repeat(np.eye(3)[None], n, axis=0)
    arm, rate, material, capacity = rng.normal(size=n), rng.normal(size=n), np.full(n, 1.0), np.full(n, 4.0)
    rows = rng.normal(size=(n, R.WIDTH))
    rows[:, R.EXTRUDING] = [1.0, 0.0, 1.0]
    out = np.full((n, BASE_WIDTH + 3 * L), np.nan)
    observation_block(nozzle, pos, vel, rot, omega, arm, rate, rows, R.NOZZLE.start, R.BODY.start,
                      R.BODY_VEL.start, R.EXTRUDING, ahead, 0.3, material, capacity, out)
    f = observation_structure(cfg)
    np.testing.assert_allclose(out[:, f["nozzle_error"]], nozzle - rows[:, R.NOZZLE])
    np.testing.assert_allclose(out[:, f["body_error"]], pos - rows[:, R.BODY])
    np.testing.assert_allclose(out[:, f["velocity"]], vel)
    np.testing.assert_allclose(out[:, f["velocity_error"]], vel - rows[:, R.BODY_VEL])
    np.testing.assert_allclose(out[:, f["rotation"]], rot.reshape(n, 9))
    np.testing.assert_allclose(out[:, f["angular_velocity"]], omega)
    np.testing.assert_allclose(out[:, f["arm_angle"]][:, 0], arm - 0.3)
    np.testing.assert_allclose(out[:, f["arm_rate"]][:, 0], rate)
    np.testing.assert_allclose(out[:, f["lookahead"]], (ahead - nozzle[:, None]).reshape(n, 3 * L))
    np.testing.assert_array_equal(out[:, f["extruding"]][:, 0], [1.0, 0.0, 1.0])
    np.testing.assert_allclose(out[:, f["material"]][:, 0], 0.25)


def test_readme_table_is_generated_from_the_layout() -> None:
    out = subprocess.run([sys.executable, str(ROOT / "docs" / "observation_table.py"), "--check"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
