"""What the shared air (sim.aero: downwash, rotor drag, arm load) costs the fleet simulator.

Runs the dome's first simulated seconds as ``bench_env.py`` does (1 UAV on one chunk; the 8-UAV
dome print, where one UAV flies and seven wait on their pads), with ``scenario.aero`` all off (the
body-drag-only model) and all on (the defaults), alternating off and on ``--repeat`` times in one
process and keeping each one's fastest CPU time (``time.process_time``: the least disturbed on a
shared machine). Then the aero kernel alone (``aero_tick``) for 8 UAVs all flying, with every UAV
in the others' wakes tested, per call. Usage::

    python benchmarks/bench_aero.py [--seconds 30] [--repeat 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from bench_env import one_chunk

from aerial_print_env.config import load_config
from aerial_print_env.envs.assets import build_assets
from aerial_print_env.envs.parallel import AerialPrintParallelEnv
from aerial_print_env.sim import aero as A

OFF = {"downwash": False, "rotor_drag": False, "arm_load": False}
ON = {"downwash": True, "rotor_drag": True, "arm_load": True}  # every effect (windy's setting)


def run(n_uavs: int, seconds: float, plan, aero_on: bool) -> tuple[float, float, int]:
    """CPU seconds of ``env.step`` over ``seconds`` simulated, the simulated time, UAVs flying at the end."""
    over: dict = {"fleet": {"count": n_uavs}, "scenario": {"aero": ON if aero_on else OFF}}
    if n_uavs == 1:
        plan = one_chunk(plan)
    env = AerialPrintParallelEnv(plan=plan, overrides=over, control_mode="residual")
    env.reset(seed=0)
    zero = np.zeros(6, np.float32)
    c0 = time.process_time()
    for _ in range(int(round(seconds / env.dt))):
        if not env.agents:
            break
        env.step({a: zero for a in env.agents})
    cpu = time.process_time() - c0
    out = (cpu, env.sim.time, int((env.sim.mission.flying & env.sim.alive).sum()))
    env.close()
    return out


def kernel_cost(n: int = 8, calls: int = 20000) -> float:
    """Microseconds per ``aero_tick`` call for ``n`` UAVs all flying, stacked in a column 1 m apart
    (every UAV in the wakes of those above it: the most downwash work)."""
    cfg = load_config(overrides={"fleet": {"count": n}})
    rng = np.random.default_rng(0)
    pos = np.c_[rng.normal(0, 0.02, (n, 2)), 1.0 + np.arange(n, dtype=float)]
    vel = rng.normal(0, 0.2, (n, 3))
    rot = np.tile(np.eye(3), (n, 1, 1))
    omega = np.zeros((n, 3))
    arm, rate = np.zeros(n), np.zeros(n)
    wind = np.array([[0.5, 0.2, 0.0]])
    act = np.zeros((n, 6), dtype=np.int64)
    act[:, 0] = np.arange(n)
    act[:, 1:5] = np.arange(4 * n).reshape(n, 4)
    ctrl = np.full(4 * n, 17.0)
    pinned = np.zeros(n, dtype=bool)
    arm_body = np.arange(n, 2 * n, dtype=np.int64)
    xfrc = np.zeros((2 * n, 6))
    sc = A.aero_scalars(cfg)
    air = np.zeros((n, A.POINTS, 3))
    A.aero_tick(pos, vel, rot, omega, arm, rate, wind, ctrl, act, pinned, arm_body, xfrc, sc, air)
    assert np.all(air[:-1, 0, 2] < -1.0)  # each UAV but the top one is in the wakes of those above it
    c0 = time.process_time()
    for _ in range(calls):
        A.aero_tick(pos, vel, rot, omega, arm, rate, wind, ctrl, act, pinned, arm_body, xfrc, sc, air)
    return (time.process_time() - c0) / calls * 1e6


def model_figures() -> list[str]:
    """The model's figures for the default airframe at hover with a full tank (the README quotes them)."""
    import math

    from aerial_print_env.flight.params import GRAVITY, VehicleParams

    cfg = load_config(None, {"scenario": {"aero": ON}})
    sc = A.aero_scalars(cfg)
    thrust = float(VehicleParams.from_fleet(cfg.fleet, n=1).mass[0]) * GRAVITY
    rho, area = sc[A.AE_RHO], sc[A.AE_DISC_AREA]
    v_h = math.sqrt(thrust / (2 * rho * area))
    radius, d_j = math.sqrt(area / math.pi), math.sqrt(2 * area / math.pi)

    def jet(s: float, r: float = 0.0) -> float:
        return A.jet_speed(s, r, thrust, rho, area, sc[A.AE_SPREAD], sc[A.AE_EDGE])

    meet = next(s for s in np.arange(0.01, 20.0, 0.01)
                if jet(s) < 0.9999 * v_h * (1 + s / math.hypot(s, radius)))
    w = jet(1.5)
    rotor = sc[A.AE_ROTOR_DRAG] * 4 * math.sqrt(thrust / 4)
    bluff = sc[A.AE_K_BODY]
    return [f"hover thrust {thrust:.1f} N on 4 rotors of {cfg.fleet.uav.rotor_radius:.3f} m: disc area {area:.3f} m^2,"
            f" induced velocity v_h {v_h:.2f} m/s, far wake 2 v_h {2 * v_h:.2f} m/s",
            f"slipstream meets the round jet {meet:.2f} m below the disc ({meet / d_j:.1f} efflux diameters)",
            f"1.5 m below a hovering UAV on its axis: downwash {w:.1f} m/s, bluff drag on a body there"
            f" {bluff * w * w:.1f} N",
            f"rotor drag at hover {rotor:.2f} N per m/s of in-plane airspeed; body bluff drag {bluff:.3f} N at 1 m/s,"
            f" {bluff * 25:.2f} N at 5 m/s"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=5, help="off/on pairs per fleet size (fastest kept)")
    args = ap.parse_args()
    for line in model_figures():
        print(line)
    plan = build_assets(load_config()).plan
    print(f"{'UAVs':>4} {'flying':>6} {'sim s':>6} {'RTF cpu, aero off':>18} {'aero on':>8} {'change':>7}")
    for n in (1, 8):
        best = {False: np.inf, True: np.inf}
        for _ in range(args.repeat):
            for on in (False, True):
                cpu, sim_s, flying = run(n, args.seconds, plan, on)
                best[on] = min(best[on], cpu)
        rtf_off, rtf_on = sim_s / best[False], sim_s / best[True]
        change = 100 * (rtf_on / rtf_off - 1)
        print(f"{n:>4} {flying:>6} {sim_s:>6.1f} {rtf_off:>17.1f}x {rtf_on:>7.1f}x {change:>6.1f}%")
    print(f"aero_tick alone, 8 UAVs all flying in one another's wakes: {kernel_cost():.2f} us per 100 Hz tick")
    print("RTF cpu: simulated seconds per CPU second of env.step, the fastest of the repeats.")


if __name__ == "__main__":
    main()
