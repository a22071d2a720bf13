"""The shared air (sim.aero): downwash against momentum theory, rotor drag, the arm's wind load, and
the fleet simulator with and without them."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.config import Config, ConfigError, load_config
from aerial_print_env.config.scenario import AeroConfig
from aerial_print_env.envs.assets import build_assets
from aerial_print_env.flight.controller import SE3Controller
from aerial_print_env.flight.params import VehicleParams
from aerial_print_env.flight.state import FleetState, FlatReference
from aerial_print_env.sim import aero as A
from aerial_print_env.sim.fleet_state import S_NOZZLE, S_OMEGA, S_POS, S_ROT, S_VEL, STATE_WIDTH, read_fleet
from aerial_print_env.sim.mjcf import FleetIndex, fleet_mjcf
from aerial_print_env.sim.world import FleetSim

from .conftest import small_config

RHO = 1.225
R_ROTOR = 0.15
AREA = 4 * math.pi * R_ROTOR ** 2  # the default airframe's 4 rotors
T_HOVER = 70.0  # N, about the default UAV's weight at full tank
S, EDGE = 0.094, 3.0


def speed(s: float, r: float = 0.0, thrust: float = T_HOVER, spread: float = S) -> float:
    return A.jet_speed(s, r, thrust, RHO, AREA, spread, EDGE)


def momentum_and_mass_flux(s: float, thrust: float = T_HOVER, spread: float = S) -> tuple[float, float]:
    """rho int U^2 dA and rho int U dA across the jet at depth ``s`` (midpoint rule, fine rings)."""
    r_max = max(EDGE * spread * s, math.sqrt(AREA / math.pi)) * 1.05
    r = (np.arange(40000) + 0.5) * r_max / 40000
    u = np.array([speed(s, x, thrust, spread) for x in r])
    da = 2 * math.pi * r * (r_max / 40000)
    return RHO * float(np.sum(u * u * da)), RHO * float(np.sum(u * da))


def test_downwash_at_the_disc_is_momentum_theorys_induced_velocity() -> None:
    v_h = math.sqrt(T_HOVER / (2 * RHO * AREA))
    assert speed(1e-9) == pytest.approx(v_h, rel=1e-6)
    assert v_h == pytest.approx(10.06, abs=0.01)  # the default airframe: 247 N/m^2 disc loading
    # the slipstream tends to the far wake's 2 v_h (a narrow jet keeps the slipstream further down)
    assert speed(30.0, spread=0.001) == pytest.approx(2 * v_h, rel=1e-3)
    # momentum flux: T / 2 through the disc (the pressure jump supplies the rest), T in the far wake
    assert momentum_and_mass_flux(1e-6)[0] == pytest.approx(T_HOVER / 2, rel=1e-3)
    radius = math.sqrt(AREA / math.pi)
    for s in (0.3, 1.0, 2.0):  # the slipstream: rho A v_h v(s) = (T / 2) v(s) / v_h
        assert momentum_and_mass_flux(s)[0] == pytest.approx(T_HOVER / 2 * (1 + s / math.hypot(s, radius)), rel=2e-3)
    for s in (4.0, 8.0):  # the round jet carries the thrust
        assert momentum_and_mass_flux(s)[0] == pytest.approx(T_HOVER, rel=2e-3)


def test_the_far_jet_decays_as_a_round_jet_and_widens_with_entrainment() -> None:
    v_h = math.sqrt(T_HOVER / (2 * RHO * AREA))
    d_j, u_j = math.sqrt(2 * AREA / math.pi), 2 * v_h  # the far wake's efflux diameter and speed
    b = math.sqrt(math.log(2) / 2) / S
    assert 5.4 < b < 6.5  # measured round jets (Pope 2000, Table 5.1): B = 5.4-6.1
    for s in (3.0, 5.0, 8.0):
        assert speed(s) == pytest.approx(b * u_j * d_j / s, rel=1e-9)
        assert speed(s, S * s) == pytest.approx(speed(s) / 2, rel=1e-9)  # the half-width grows as S s
    masses = [momentum_and_mass_flux(s)[1] for s in (3.0, 5.0, 8.0)]
    assert masses[0] < masses[1] < masses[2]  # the jet entrains air
    # the slipstream and the jet meet near the end of a round jet's potential core (~6 d_J)
    s_meet = next(s for s in np.arange(0.1, 10.0, 0.01) if speed(s) < 0.999 * u_j * 0.5 * (
        1 + s / math.hypot(s, math.sqrt(AREA / math.pi))))
    assert 4.5 < s_meet / d_j < 7.5


def test_no_downwash_above_the_disc_outside_the_jet_or_without_thrust() -> None:
    assert speed(-0.5) == 0.0 and speed(0.0) == 0.0
    assert speed(0.5, 1.0) == 0.0  # beside the slipstream
    assert speed(5.0, EDGE * S * 5.0 * 1.01) == 0.0 and speed(5.0, EDGE * S * 5.0 * 0.99) > 0.0
    assert speed(1.0, thrust=0.0) == 0.0


@settings(max_examples=200, deadline=None)
@given(st.floats(0.01, 20.0), st.floats(0.0, 3.0), st.floats(1.0, 140.0))
def test_downwash_is_bounded_by_the_far_wake_and_falls_off_the_axis(s: float, r: float, thrust: float) -> None:
    v_h = math.sqrt(thrust / (2 * RHO * AREA))
    w = speed(s, r, thrust)
    assert 0.0 <= w <= 2 * v_h * (1 + 1e-12)
    assert speed(s, r + 0.05, thrust) <= w + 1e-12


def _blow(points: np.ndarray, origin: np.ndarray, axis: np.ndarray, thrust: np.ndarray, blowing: np.ndarray,
          downwash: bool = True) -> np.ndarray:
    n = len(origin)
    air = np.zeros((n, points.shape[1], 3))
    sc = A.aero_scalars(small_config(scenario={"aero": {"downwash": downwash}}))
    sc[A.AE_DISC_AREA] = AREA
    A.add_downwash(points, origin, axis, thrust, blowing, np.zeros((n, 3)), sc, air)
    return air


def test_a_uav_below_another_is_blown_down_its_own_wake_and_docked_ones_excluded() -> None:
    origin = np.array([[0.0, 0.0, 3.0], [0.1, 0.0, 1.8]])
    points = origin[:, None, :] + np.array([0.0, 0.0, -0.3])[None, None, :]
    down = np.tile([0.0, 0.0, -1.0], (2, 1))
    air = _blow(points, origin, down, np.array([T_HOVER, T_HOVER]), np.array([True, True]))
    assert np.all(air[0] == 0.0)  # nothing above the top UAV blows on it, nor its own wake
    assert air[1, 0, 2] == pytest.approx(-speed(1.5, 0.1))
    assert air[1, 0, 2] < -15.0 and air[1, 0, 0] == 0.0
    assert np.all(_blow(points, origin, down, np.array([T_HOVER, T_HOVER]), np.array([False, True])) == 0.0)
    # a tilted UAV's jet leaves along its -z body axis
    tilt = np.array([[math.sin(0.3), 0.0, -math.cos(0.3)], [0.0, 0.0, -1.0]])
    on_axis = origin[0] + 1.2 * tilt[0]
    air = _blow(np.stack([origin[0][None], on_axis[None]]), origin, tilt, np.array([T_HOVER, 0.0]),
                np.array([True, True]))
    assert air[1, 0] == pytest.approx(speed(1.2) * tilt[0])


def test_rotor_drag_opposes_the_in_plane_airspeed_in_proportion() -> None:
    cfg = small_config(scenario={"aero": {"rotor_drag": True}})
    c = A.aero_scalars(cfg)[A.AE_ROTOR_DRAG]
    z = np.array([0.0, 0.0, 1.0])
    thrusts = np.full(4, T_HOVER / 4)
    f1, f2 = np.empty(3), np.empty(3)
    u = np.array([-2.0, 0.5, 3.0])  # the body flies +x through still air, with an axial inflow
    A.rotor_drag(u, z, thrusts, c, f1)
    A.rotor_drag(2 * u, z, thrusts, c, f2)
    assert f1[2] == 0.0 and f1[0] < 0.0 and f1[1] > 0.0  # in the rotor plane, along the relative air
    assert np.cross(f1, [u[0], u[1], 0.0]) == pytest.approx(np.zeros(3), abs=1e-12)
    assert f2 == pytest.approx(2 * f1, rel=1e-12)
    r = R_ROTOR if cfg.fleet.uav.rotor_radius == R_ROTOR else cfg.fleet.uav.rotor_radius
    mass_flow = 4 * RHO * math.pi * r ** 2 * math.sqrt(T_HOVER / 4 / (2 * RHO * math.pi * r ** 2))
    assert np.linalg.norm(f1) == pytest.approx(0.36 * mass_flow * math.hypot(2.0, 0.5), rel=1e-9)
    off = A.aero_scalars(small_config(scenario={"aero": {"rotor_drag": False}}))[A.AE_ROTOR_DRAG]
    A.rotor_drag(u, z, thrusts, off, f1)
    assert np.all(f1 == 0.0)


def test_the_default_rotor_drag_factor_is_rotorpys_hummingbird() -> None:
    k_d, k_eta, r, thrust = 1.19e-4, 5.57e-6, 0.10, 1.2  # RotorPy hummingbird_params.py
    omega = math.sqrt(thrust / k_eta)
    kappa = AeroConfig().rotor_drag_factor
    assert kappa * math.sqrt(RHO * math.pi * r * r / 2) * math.sqrt(thrust) == pytest.approx(k_d * omega, rel=0.01)


def test_the_wind_load_on_a_passive_arm_is_a_joint_torque() -> None:
    cfg = small_config(fleet={"arm": {"mode": "passive"}}, scenario={"aero": {"arm_load": True}})
    model = mujoco.MjModel.from_xml_string(fleet_mjcf(cfg.fleet, n_uavs=1, contacts=False))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    idx = FleetIndex.from_model(model, 1)
    arm_body = A.arm_bodies(model, 1)[0]
    sc = A.aero_scalars(cfg)
    l_g = cfg.fleet.arm.length_to_nozzle
    nozzle = data.site_xpos[idx.nozzle_site[0]].copy()
    joint = nozzle + np.array([0.0, 0.0, l_g])
    wind = np.array([6.0, 0.0, 0.0])
    wrench = np.empty(6)
    A.arm_wrench(wind, wind, joint, nozzle, sc[A.AE_K_LINK], sc[A.AE_K_HEAD], l_g, wrench)
    f_link = sc[A.AE_K_LINK] * l_g * 36.0
    f_head = sc[A.AE_K_HEAD] * 36.0
    assert wrench[0] == pytest.approx(f_link + f_head) and wrench[1:3] == pytest.approx([0.0, 0.0])
    assert data.xipos[arm_body] == pytest.approx(nozzle)  # the wrench acts about the arm's centre of mass
    qfrc = np.zeros(model.nv)
    mujoco.mj_applyFT(model, data, wrench[:3].copy(), wrench[3:].copy(), data.xipos[arm_body].copy(), arm_body, qfrc)
    # about the joint's +y axis a +x push on the hanging arm swings the nozzle toward +x: torque -(...)
    tau = qfrc[idx.arm_qvel[0]]
    assert tau == pytest.approx(-(f_link * l_g / 2 + f_head * l_g), rel=1e-9)
    assert abs(tau) > 1e-3
    # the axial airspeed of a hanging link loads only the head
    A.arm_wrench(np.array([0.0, 0.0, -6.0]), np.zeros(3), joint, nozzle, sc[A.AE_K_LINK], sc[A.AE_K_HEAD], l_g,
                 wrench)
    assert np.all(wrench == 0.0)


def _hover_pair(cfg: Config, top_blows: bool, seconds: float = 3.0) -> tuple[np.ndarray, np.ndarray]:
    """UAV 1 hovering 1.5 m below UAV 0 (0.1 m aside) under SE(3) control with sim.aero each tick;
    UAV 0 docked (pinned, not blowing) unless ``top_blows``: the lower UAV's nozzle error (m) and
    its vertical aerodynamic force (N) per tick."""
    fleet = cfg.fleet
    model = mujoco.MjModel.from_xml_string(fleet_mjcf(fleet, n_uavs=2, pads=[[0, 0, 2.5], [0.1, 0, 1.0]],
                                                      contacts=False))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    idx = FleetIndex.from_model(model, 2)
    dt, nstep = 0.01, int(round(0.01 / model.opt.timestep))
    params = VehicleParams.from_fleet(fleet, n=2)
    ctl = SE3Controller(params, cfg.flight, on_invalid="flag", dt=dt)
    st0 = np.empty((2, STATE_WIDTH))
    arm = fleet.arm
    qadr, vadr = idx.qpos[:, 0].astype(np.int64), idx.qvel[:, 0].astype(np.int64)
    no_arm = np.full(2, -1, dtype=np.int64)
    read_fleet(data.qpos, data.qvel, qadr, vadr, no_arm, no_arm, arm.tilt, arm.length_to_joint,
               arm.length_to_nozzle, st0)
    ref = FlatReference.hover(st0[:, S_POS].copy())
    target = st0[:, S_NOZZLE].copy()
    act = np.zeros((2, 6), dtype=np.int64)
    act[:, 0], act[:, 1:5] = idx.body, idx.ctrl
    pinned = np.array([not top_blows, False])
    sc, arm_body = A.aero_scalars(cfg), A.arm_bodies(model, 2)
    air = np.zeros((2, A.POINTS, 3))
    err, force = [], []
    for _ in range(int(seconds / dt)):
        st = np.empty((2, STATE_WIDTH))
        read_fleet(data.qpos, data.qvel, qadr, vadr, no_arm, no_arm, arm.tilt, arm.length_to_joint,
                   arm.length_to_nozzle, st)
        rot = st[:, S_ROT].reshape(2, 3, 3)
        thrust, _ = ctl.compute(FleetState(st[:, S_POS], st[:, S_VEL], rot, st[:, S_OMEGA]), ref)
        data.ctrl[idx.ctrl[1]] = thrust[1]
        data.ctrl[idx.ctrl[0]] = thrust[0] if top_blows else 0.0
        A.aero_tick(st[:, S_POS], st[:, S_VEL], rot, st[:, S_OMEGA], np.full(2, arm.tilt), np.zeros(2),
                    np.zeros((1, 3)), data.ctrl, act, pinned, arm_body, data.xfrc_applied, sc, air)
        force.append(data.xfrc_applied[idx.body[1], 2] + data.xfrc_applied[arm_body[1], 2])
        mujoco.mj_step(model, data, nstep)
        if not top_blows:  # the top UAV stays put on its "pad" in the air
            data.qpos[idx.qpos[0]] = np.r_[st0[0, S_POS], 1.0, 0.0, 0.0, 0.0]
            data.qvel[idx.qvel[0]] = 0.0
        read_fleet(data.qpos, data.qvel, qadr, vadr, no_arm, no_arm, arm.tilt, arm.length_to_joint,
                   arm.length_to_nozzle, st)
        err.append(np.linalg.norm(st[1, S_NOZZLE] - target[1]))
    return np.array(err), np.array(force)


def test_a_uav_hovering_below_another_is_pushed_down_and_its_controller_holds_the_load() -> None:
    cfg = small_config()
    alone_err, alone_force = _hover_pair(cfg, top_blows=False)
    below_err, below_force = _hover_pair(cfg, top_blows=True)
    assert np.all(np.abs(alone_force) < 1e-6)  # still air, nobody blowing, hovering at rest
    assert np.all(below_force < -5.0)  # ~19 m/s of downwash on a 0.08 m^2 body: ~18 N down
    assert below_err.max() > 10 * max(alone_err.max(), 1e-4)  # it sinks ...
    # ... until the position term of plain SE(3) (no integral by default) holds the extra load:
    # a steady sag of F / (kx m)
    mass = float(VehicleParams.from_fleet(cfg.fleet, n=2).mass[1])
    assert np.ptp(below_err[-30:]) < 1e-3
    assert below_err[-1] == pytest.approx(-below_force[-1] / (cfg.flight.kx * mass), rel=0.1)


def _run(cfg: Config, plan, steps: int) -> tuple[np.ndarray, FleetSim]:
    a = build_assets(cfg, plan)
    sim = FleetSim(cfg, a.graph, a.tracks)
    traj = []
    for _ in range(steps):
        sim.step()
        traj.append(np.r_[sim.data.qpos.copy(), sim.data.qvel.copy()])
    return np.array(traj), sim


def test_the_fleet_simulator_with_the_aero_switches_off_is_the_old_body_drag_exactly(plan, tmp_path) -> None:
    base = {"env": {"cache_dir": str(tmp_path)}}
    wind = {"mean": [2.0, -1.0, 0.0], "gust_model": "ou", "gust_std": [0.5, 0.5, 0.2]}
    off = small_config(**base, scenario={"wind": wind,
                                         "aero": {"downwash": False, "rotor_drag": False, "arm_load": False}})
    # the aero path with every effect but the body drag zeroed: the same body drag rule, bit for bit
    same = small_config(**base, scenario={"wind": wind, "aero": {"downwash": True, "rotor_drag_factor": 0.0,
                                                                 "arm_link_cd": 0.0, "extruder_drag_area": 0.0}})
    on = small_config(**base, scenario={"wind": wind, "aero": {"rotor_drag": True, "arm_load": True}})
    a, sim_off = _run(off, plan, 150)
    b, _ = _run(same, plan, 150)
    c, sim_on = _run(on, plan, 150)
    assert not sim_off._aero and sim_on._aero
    assert np.array_equal(a, b)  # one UAV flies in these 3 s, so nobody is in another's wake
    assert not np.array_equal(a, c)
    flying = sim_on.mission.flying & sim_on.alive
    assert flying.any() and np.all(sim_on.data.xfrc_applied[sim_on._arm_body[flying], 0:3] != 0.0)
    assert np.all(sim_on.data.xfrc_applied[sim_on._arm_body[~flying]] == 0.0)


def test_aero_config_is_validated() -> None:
    with pytest.raises(ConfigError, match="jet_spread"):
        load_config(overrides={"scenario": {"aero": {"jet_spread": 0.0}}})
    with pytest.raises(ConfigError, match="nope"):
        load_config(overrides={"scenario": {"aero": {"nope": 1.0}}})
    assert AeroConfig().enabled and not AeroConfig(downwash=False, rotor_drag=False, arm_load=False).enabled
