"""How much of the ``noisy`` error can a residual remove? Replace the noisy position and velocity
in the SE(3) law by a better estimate, at the controller rate, and measure the beads.

    python baselines/noise_ceiling.py                      # plain, the true state, Kalman estimates
    python baselines/noise_ceiling.py --seeds 1000-1003 --sigma-a 0.3 1 3

The residual runs at the 100 Hz controller rate and adds kx (x_m - x_hat) + kv (v_m - v_hat) to
the desired acceleration, so the law acts on the estimate (x_hat, v_hat) instead of the measurement
(x_m, v_m). ``truth`` uses the simulator's true state: the most any residual on position and
velocity could gain. ``kalman`` uses a steady-state Kalman filter per axis on position and velocity,
driven by the commanded specific force (rotor thrust along the measured body z over the model mass),
with white acceleration noise ``sigma_a`` as its process model. Attitude noise is left in.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
from scipy.linalg import solve_discrete_are

import aerial_print_env  # noqa: F401  (registers AerialPrint-v0)
from aerial_print_env.config import load_config
from aerial_print_env.evaluation.cli_args import parse_seeds
from aerial_print_env.flight.params import GRAVITY

RESIDUAL_ACC = 3.0  # m/s^2 at |a| = 1: room for the correction, never clipped in practice


def kalman_gain(dt: float, sigma_a: float, sigma_p: float, sigma_v: float) -> np.ndarray:
    """Steady-state gain (2, 2) of the filter on (position, velocity) with both measured."""
    F = np.array([[1.0, dt], [0.0, 1.0]])
    G = np.array([0.5 * dt * dt, dt])
    Q = sigma_a**2 * np.outer(G, G)
    R = np.diag([sigma_p**2, sigma_v**2])
    P = solve_discrete_are(F.T, np.eye(2), Q, R)
    return P @ np.linalg.inv(P + R)


def episode(env: gym.Env, seed: int, mode: str, gain: np.ndarray | None) -> float:
    """Bead RMS (mm) of one 10 s window with the residual of ``mode`` (none, truth, kalman)."""
    env.reset(seed=seed)
    sim = env.unwrapped.sim
    kx, kv, dt = sim.config.flight.kx, sim.config.flight.kv, env.unwrapped.dt
    x_hat = v_hat = acc = None
    while True:
        m = sim.measured
        xm, vm = m.position[0], m.velocity[0]
        if mode == "truth":
            x_hat, v_hat = sim.pos[0], sim.vel[0]
        elif mode == "kalman":
            if x_hat is None:
                x_hat, v_hat = xm.copy(), vm.copy()
            else:
                xp, vp = x_hat + v_hat * dt + 0.5 * acc * dt * dt, v_hat + acc * dt
                x_hat = xp + gain[0, 0] * (xm - xp) + gain[0, 1] * (vm - vp)
                v_hat = vp + gain[1, 0] * (xm - xp) + gain[1, 1] * (vm - vp)
        action = np.zeros(6, np.float32)
        if mode != "none":
            action[:3] = np.clip((kx * (xm - x_hat) + kv * (vm - v_hat)) / RESIDUAL_ACC, -1.0, 1.0)
        body_z = m.rotation[0][:, 2].copy()
        _, _, terminated, truncated, info = env.step(action)
        thrust = sim.data.ctrl[sim.index.ctrl[0]].sum()
        acc = body_z * thrust / sim.controller.params.mass[0] - np.array([0.0, 0.0, GRAVITY])
        if terminated or truncated:
            return float(info["metrics"]["rms_mm"])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="noisy")
    p.add_argument("--seeds", default="1000-1009")
    p.add_argument("--sigma-a", type=float, nargs="+", default=[0.3, 1.0, 3.0],
                   help="process noise of the Kalman filters to try, m/s^2")
    p.add_argument("--out", type=Path, default=None, help="also write the table (Markdown) to this file")
    args = p.parse_args(argv)
    seeds = parse_seeds(args.seeds)
    over = {"env": {"control_mode": "residual", "start": "segment", "max_episode_s": 10.0,
                    "policy_rate_hz": load_config(None).flight.controller_rate_hz,
                    "residual_acceleration": RESIDUAL_ACC, "action_out_of_bounds": "clip"}}
    env = gym.make("AerialPrint-v0", scenario=args.scenario, overrides=over)
    noise = env.unwrapped.config.scenario.noise
    runs = [("none", None, "plain SE(3)"), ("truth", None, "true position and velocity")]
    for s in args.sigma_a:
        runs.append(("kalman", kalman_gain(env.unwrapped.dt, s, noise.position_std, noise.velocity_std),
                     f"Kalman estimate, sigma_a = {s:g} m/s^2"))
    lines = [f"| {args.scenario}, {len(seeds)} seeds, residual at 100 Hz | RMS mm |", "|---|---:|"]
    print("\n".join(lines))
    for mode, gain, label in runs:
        rms = [episode(env, s, mode, gain) for s in seeds]
        lines.append(f"| {label} | {np.mean(rms):.2f} ± {np.std(rms):.2f} |")
        print(lines[-1], flush=True)
    env.close()
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
