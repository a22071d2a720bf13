"""How much of the ``disturbed`` error can a residual remove? Feed the simulator's exact external
force forward through the SE(3) law's residual, at the controller rate, and measure the beads.

    python baselines/disturbance_ceiling.py --out baselines/results/disturbance_ceiling.md
    python baselines/disturbance_ceiling.py --seeds 1000-1003

Every row runs the same 10 s single-UAV windows (``start="segment"``, the seeds of the evaluation)
with the residual at the 100 Hz controller rate (but one):

- ``plain SE(3)``: the zero residual.
- ``SE(3) + nozzle DOB``: the evaluation's ``se3_dob``
  (:func:`aerial_print_env.evaluation.controllers.observer_actor` on the env's own observation: the
  setpoint offset by minus the 1 s filtered, commanded-referenced nozzle error, clipped at the
  evaluation's ``residual_position`` of 8 mm), once at the evaluation's 10 Hz (the reference of the
  table's ratios) and once at 100 Hz like the other rows.
- ``wind force fed forward (oracle)``: before each controller tick the force that tick will apply
  to the UAV (the drag of :mod:`aerial_print_env.sim.aero` / ``sim.disturbances`` on its body and
  the load on its arm body, computed as the simulator computes it, with the next gust of a copy of
  its wind, on the true state; MuJoCo holds ``xfrc_applied`` over the tick) is cancelled by the
  residual acceleration -F / m, with m the whole vehicle's mass (body, tank with the material
  left, arm). The body then holds its reference, but the nozzle does not: to cancel a horizontal
  force the thrust must lean into the wind by about F / (m g), and that tilt moves the nozzle at
  the end of the 0.45 m arm (in seed 1000 a steady ~1 mm; the body's mean error is 0.05 mm). The
  oracle does not cancel this, nor the moment of the drag (it acts at the body's origin, above the
  vehicle's centre of mass, where the arm hangs), any moment of an arm load (off in ``disturbed``),
  the passive arm's swing, the motor lag or the law's own tracking error.
- ``oracle + nozzle DOB``: the oracle plus the DOB's setpoint offset, from a filter of the same
  form on the true nozzle error measured from where the setpoint offset sent the nozzle (the
  env's filter would also subtract a_acc / kx for the oracle's acceleration, which here cancels a
  force rather than moving the equilibrium).
- ``wind force one tick late + nozzle DOB``: what an ideal force sensor (an accelerometer with the
  thrust and the vehicle's mass known exactly, no noise) could give: the force the previous tick
  applied (MuJoCo's ``xfrc_applied`` on body and arm body, as it stands after the step) fed forward,
  plus the DOB; once at the controller rate and once at the evaluation's 10 Hz (the force of the
  step's last tick, held for the next step: a residual policy's rate).
- ``wind force low-passed over 0.2 s + nozzle DOB``: the late force through a first-order filter of
  0.2 s, as a noisy accelerometer's estimate would need.
- ``SE(3) + integral + nozzle DOB``: no oracle: the DOB at 100 Hz on the SE(3) law with the
  integral gain of the evaluation's ``se3_integral`` (``flight.ki`` = 4), which estimates the force
  on the body from its position error (a residual could integrate the same error itself).
- ``disturbed without wind``: plain SE(3) in ``disturbed`` with the wind off (arm, payload, motor
  lag stay): what cancelling the wind perfectly would leave.
- ``nominal``: plain SE(3) in ``nominal`` (no disturbance at all), the floor.

``disturbed`` measures the state exactly (no sensor noise), so the noise ceiling's "true position
and velocity" row would repeat the oracle row and is left out. Every residual is clipped to the
action space; clipped ticks are counted and reported.
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import aerial_print_env  # noqa: F401  (registers AerialPrint-v0)
from aerial_print_env.config import load_config
from aerial_print_env.envs.observation import observation_structure
from aerial_print_env.evaluation.cli_args import parse_seeds
from aerial_print_env.evaluation.controllers import DEFAULT_KI, OBSERVER_ENV, observer_actor
from aerial_print_env.sim.aero import POINTS, aero_tick
from aerial_print_env.sim.disturbances import quadratic_drag
from aerial_print_env.sim.references import NOZZLE
from aerial_print_env.sim.world import FleetSim

RESIDUAL_ACC = 3.0  # m/s^2 at |a| = 1: room for the oracle (the drag asks ~0.02-0.1 m/s^2), never clipped in practice
RESIDUAL_POS = 0.008  # m at |a| = 1: the evaluation's (baselines/configs/eval.yaml), so the DOB clips where it does
SE3_DOB_EVAL_MM = 0.71  # se3_dob in disturbed in baselines/results/summary.md (10 Hz, the same seeds)
EVAL_RATE_HZ = 10.0  # the evaluation's policy rate (baselines/configs/eval.yaml)
MODES = ("none", "dob", "oracle", "oracle_dob", "late_dob", "smooth_dob")
SMOOTH_S = 0.2  # the low-pass of the smooth_dob row's force, s


def overrides(extra: dict | None = None, rate_hz: float | None = None) -> dict:
    """The env settings of every row: residual mode at the controller rate (or ``rate_hz``), the
    evaluation's windows and DOB filter (observation only), the action clipped into its box; plus
    the row's ``extra`` sections (``scenario``, ``flight``)."""
    env = {"control_mode": "residual", "start": "segment", "max_episode_s": 10.0,
           "policy_rate_hz": rate_hz or load_config(None).flight.controller_rate_hz,
           "residual_acceleration": RESIDUAL_ACC, "residual_position": RESIDUAL_POS,
           "action_out_of_bounds": "clip", **OBSERVER_ENV}
    return {"env": env, **(extra or {})}


def vehicle_mass(sim: FleetSim) -> float:
    """UAV 0's whole mass now, kg: every body of its tree (body, tank with material, arm)."""
    m = sim.model
    root = m.body_rootid[sim.index.body[0]]
    return float(m.body_mass[m.body_rootid == root].sum())


def external_force(sim: FleetSim) -> np.ndarray:
    """The external force (3,) N that the next controller tick applies to UAV 0 (body plus arm body),
    computed as :meth:`FleetSim.step` will: the wind after one more gust step (of a copy, so the
    episode's draws are untouched), the drag on the true state, the previous tick's rotor commands
    (they enter only the rotor drag, off in ``disturbed``; the other UAVs' downwash: none, one UAV)."""
    if not sim._drag:
        return np.zeros(3)
    wind = sim.wind
    if wind.enabled_gusts:
        wind = copy.deepcopy(wind)
        wind.step(sim.dt)
    field = np.ascontiguousarray(wind.field())
    if not sim._aero:
        f = np.empty((sim.n, 3))
        quadratic_drag(field, sim.vel, sim._k_drag, f)
        return f[0]
    xfrc = np.zeros_like(sim.data.xfrc_applied)
    aero_tick(sim.pos, sim.vel, sim.rot, sim.omega, sim.arm_angle, sim.arm_rate, field, sim.data.ctrl.copy(),
              sim._actuators, np.zeros(sim.n, bool), sim._arm_body, xfrc, sim._aero_scalars,
              np.zeros((sim.n, POINTS, 3)))
    return xfrc[sim.index.body[0], :3] + xfrc[sim._arm_body[0], :3]


def applied_force(sim: FleetSim) -> np.ndarray:
    """The external force (3,) N the last controller tick applied to UAV 0 (body plus arm body)."""
    x = sim.data.xfrc_applied
    return x[sim.index.body[0], :3] + x[sim._arm_body[0], :3]


class NozzleFilter:
    """The DOB's filter on the true nozzle error, measured from where the setpoint offset sent it:
    f += (1 - exp(-dt / tau)) (e - f), f = 0 at reset (the env's ``filtered_error``, less a_acc / kx)."""

    def __init__(self, dt: float, tau: float) -> None:
        self.alpha = 1.0 - np.exp(-dt / tau)
        self.f = np.zeros(3)

    def fold(self, sim: FleetSim, offset: np.ndarray) -> None:
        e = sim.nozzle[0] - sim.reference_rows()[0, NOZZLE] - offset
        self.f += self.alpha * (e - self.f)


def episode(env: gym.Env, seed: int, mode: str) -> tuple[float, int, int]:
    """Bead RMS (mm) of one 10 s window with the residual of ``mode`` (``MODES``), the number of
    ticks at which the residual was clipped, and the number of ticks."""
    obs, _ = env.reset(seed=seed)
    base = env.unwrapped
    sim, cfg = base.sim, base.config.env
    dob = observer_actor(env.action_space, cfg) if mode == "dob" else None
    layout = observation_structure(cfg)
    rot, err = layout["rotation"], layout["filtered_error"]
    filt = NozzleFilter(base.dt, cfg.error_filter_s) if mode.endswith("_dob") and mode != "dob" else None
    late = np.zeros(3)  # the force the last tick applied (late_dob), or its low-pass (smooth_dob)
    keep = np.exp(-base.dt / SMOOTH_S) if mode == "smooth_dob" else 0.0
    clipped = ticks = 0
    while True:
        raw = np.zeros(6)
        if mode in ("oracle", "oracle_dob"):
            raw[:3] = -external_force(sim) / vehicle_mass(sim) / RESIDUAL_ACC
        if mode in ("late_dob", "smooth_dob"):
            raw[:3] = -late / vehicle_mass(sim) / RESIDUAL_ACC
        if filt is not None:
            raw[3:] = -filt.f / RESIDUAL_POS
        action = np.clip(raw, -1.0, 1.0).astype(np.float32)
        if dob is not None:
            action = dob(obs)  # clips itself: count where it had to
            raw[3:] = -(np.asarray(obs[rot], float).reshape(3, 3) @ np.asarray(obs[err], float)) / RESIDUAL_POS
        clipped += bool(np.any(np.abs(raw) > 1.0))
        ticks += 1
        obs, _, terminated, truncated, info = env.step(action)
        if filt is not None:
            filt.fold(sim, action[3:].astype(float) * RESIDUAL_POS)
        late = keep * late + (1.0 - keep) * applied_force(sim)
        if terminated or truncated:
            return float(info["metrics"]["rms_mm"]), clipped, ticks


def rows_of() -> list[tuple[str, str, dict | None, str, float | None]]:
    """The table's rows: (label, scenario, extra override sections, residual mode, policy rate in Hz
    or None for the controller rate, which the oracle needs: it predicts one tick); the second row
    is the reference the ratios are taken to."""
    calm = {"scenario": {"wind": {"mean": [0.0, 0.0, 0.0], "gust_model": "none"}}}
    integral = {"flight": {"ki": DEFAULT_KI}}
    return [("plain SE(3)", "disturbed", None, "none", None),
            ("SE(3) + nozzle DOB (se3_dob) at 10 Hz, as evaluated", "disturbed", None, "dob", EVAL_RATE_HZ),
            ("SE(3) + nozzle DOB (se3_dob) at 100 Hz", "disturbed", None, "dob", None),
            ("wind force fed forward (oracle)", "disturbed", None, "oracle", None),
            ("oracle + nozzle DOB", "disturbed", None, "oracle_dob", None),
            ("wind force one tick late + nozzle DOB (an ideal accelerometer)", "disturbed", None, "late_dob", None),
            ("wind force one step late + nozzle DOB at 10 Hz (the policy's rate)", "disturbed", None, "late_dob",
             EVAL_RATE_HZ),
            (f"wind force low-passed over {SMOOTH_S} s + nozzle DOB", "disturbed", None, "smooth_dob", None),
            ("SE(3) + integral + nozzle DOB (no oracle)", "disturbed", integral, "dob", None),
            ("disturbed without wind, plain SE(3)", "disturbed", calm, "none", None),
            ("nominal, plain SE(3) (floor)", "nominal", None, "none", None)]


def summary(results: list[tuple[str, list[float], int, int]], n_seeds: int) -> list[str]:
    """The Markdown table of ``results`` (label, RMS per seed, clipped steps, steps; in
    :func:`rows_of`'s order) with each row's ratio to se3_dob as evaluated, and the conclusion."""
    ref = float(np.mean(results[1][1]))
    lines = [f"| disturbed, {n_seeds} seeds, residual at 100 Hz | RMS mm | vs se3_dob | clipped steps |",
             "|---|---:|---:|---:|"]
    for label, rms, clipped, ticks in results:
        lines.append(f"| {label} | {np.mean(rms):.2f} ± {np.std(rms):.2f} | {np.mean(rms) / ref:.2f}"
                     f" | {clipped} / {ticks} |")
    residual = results[1:-2]  # the rows with a residual in the windy world
    best = min(residual, key=lambda r: np.mean(r[1]))
    low, floor, target = float(np.mean(best[1])), float(np.mean(results[-1][1])), 0.8 * ref
    lines += ["", f"se3_dob as evaluated: {ref:.3f} mm in these windows (baselines/results/summary.md:"
              f" {SE3_DOB_EVAL_MM} mm); the issue's target, 20 % below it: {target:.3f} mm. Best residual"
              f" row: {best[0]}, {low:.3f} mm ({low / ref - 1:+.1%}), the target"
              f" {'reached' if low <= target else 'not reached'}; the floor (nominal) {floor:.3f} mm"
              f" ({floor / ref - 1:+.1%}) puts the target {'within' if floor <= target else 'beyond'} the bound."]
    if sum(r[2] for r in results):
        lines.append("Some residuals were clipped to the action space (clipped steps above).")
    return lines


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="1000-1009")
    p.add_argument("--out", type=Path, default=None, help="also write the table (Markdown) to this file")
    args = p.parse_args(argv)
    seeds = parse_seeds(args.seeds)
    results: list[tuple[str, list[float], int, int]] = []
    envs: dict[tuple, gym.Env] = {}
    for label, scenario, extra, mode, rate in rows_of():
        key = (scenario, repr(extra), rate)
        if key not in envs:
            envs[key] = gym.make("AerialPrint-v0", scenario=scenario, overrides=overrides(extra, rate))
        runs = [episode(envs[key], s, mode) for s in seeds]
        results.append((label, [r[0] for r in runs], sum(r[1] for r in runs), sum(r[2] for r in runs)))
        print(f"{label}: {np.mean(results[-1][1]):.3f} mm", file=sys.stderr, flush=True)
    for env in envs.values():
        env.close()
    lines = summary(results, len(seeds))
    table = "\n".join(lines)
    print(table)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        cmd = "python baselines/disturbance_ceiling.py " + " ".join(argv if argv is not None else sys.argv[1:])
        head = f"_`{cmd.strip()}`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}_\n\n"
        args.out.write_text(head + table + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
