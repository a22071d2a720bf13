"""The generated fleet MJCF: names, masses, actuators, arm modes, tank mass, rates."""

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aerial_print_env.config import FleetConfig, UAVConfig
from aerial_print_env.flight.allocation import ROTOR_SPIN
from aerial_print_env.flight.kinematics import forward
from aerial_print_env.flight.params import GRAVITY, VehicleParams
from aerial_print_env.sim.mjcf import FleetIndex, TankMass, fleet_mjcf

FLEET = FleetConfig(count=3)


def _model(mode="rigid", n=3, **kw):
    m = mujoco.MjModel.from_xml_string(fleet_mjcf(FLEET, n_uavs=n, arm_mode=mode, **kw))
    return m, mujoco.MjData(m), FleetIndex.from_model(m)


@pytest.mark.parametrize("mode", ["rigid", "passive", "actuated"])
def test_every_uav_has_its_named_parts(mode):
    m, d, idx = _model(mode)
    assert idx.n == 3
    assert m.nu == 3 * (4 + (mode == "actuated"))
    has_joint = mode != "rigid"
    assert np.all((idx.arm_qpos >= 0) == has_joint)
    assert np.all((idx.arm_ctrl >= 0) == (mode == "actuated"))
    assert np.all(idx.nozzle_site >= 0) and np.all(idx.tank_body >= 0)
    for i in range(3):
        for k in range(4):
            a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"uav_{i}_rotor_{k}")
            gear = [0, 0, 1, 0, 0, ROTOR_SPIN[k] * FLEET.uav.torque_coefficient]
            np.testing.assert_allclose(m.actuator_gear[a], gear)
            np.testing.assert_allclose(m.actuator_ctrlrange[a], [0, FLEET.uav.max_rotor_thrust])


def test_masses_and_hover_keyframe_match_the_vehicle_params():
    m, d, idx = _model()
    p = VehicleParams.from_fleet(FLEET)
    np.testing.assert_allclose(m.body_subtreemass[idx.body], p.mass)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    np.testing.assert_allclose(d.ctrl[idx.ctrl], np.repeat(p.mass[:, None] * GRAVITY / 4, 4, 1))
    mujoco.mj_step(m, d, nstep=500)  # one second open loop at the hover thrust
    np.testing.assert_allclose(d.qvel[idx.qvel], 0.0, atol=1e-6)


def test_rotor_thrust_and_yaw_reaction():
    m, d, idx = _model(n=1)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.ctrl[idx.ctrl[0]] = [10.0, 0.0, 10.0, 0.0]  # the clockwise pair only: +z yaw torque
    mujoco.mj_forward(m, d)
    mujoco.mj_step(m, d)
    assert d.qvel[idx.qvel[0, 5]] > 0  # yaw rate about +z (body frame)


def test_site_nozzle_matches_forward_kinematics():
    for mode in ("rigid", "passive"):
        m, d, idx = _model(mode, n=1)
        rng = np.random.default_rng(3)
        q = idx.qpos[0]
        d.qpos[q[:3]] = rng.normal(size=3)
        d.qpos[q[3:]] = Rotation.random(random_state=4).as_quat(scalar_first=True)
        theta = FLEET.arm.tilt
        if idx.arm_qpos[0] >= 0:
            theta = 0.3
            d.qpos[idx.arm_qpos[0]] = theta
        mujoco.mj_forward(m, d)
        p, axis = forward(d.xpos[idx.body[0]], d.xmat[idx.body[0]].reshape(3, 3), theta,
                          FLEET.arm.length_to_joint, FLEET.arm.length_to_nozzle)
        np.testing.assert_allclose(d.site_xpos[idx.nozzle_site[0]], p, atol=1e-9)


def test_tank_mass_falls_by_extruded_volume_times_density():
    m, d, idx = _model(n=2)
    tank = TankMass(m, idx, FLEET)
    before = m.body_mass[idx.tank_body].copy()
    mujoco.mj_resetDataKeyframe(m, d, 0)
    qpos = d.qpos.copy()
    used = np.array([0.5e-3, 1.5e-3])
    tank.set(tank.capacity - used)
    np.testing.assert_allclose(before - m.body_mass[idx.tank_body], used * FLEET.extruder.density)
    np.testing.assert_allclose(d.qpos, qpos)  # mj_setConst ran on a scratch MjData
    np.testing.assert_allclose(m.body_subtreemass[idx.body], VehicleParams.from_fleet(
        FLEET, material_m3=tank.capacity - used, n=2).mass)
    with pytest.raises(ValueError, match="capacity"):
        tank.set(np.array([-1.0, 0.0]))


def test_rates_modes_and_pads_are_checked():
    m, _, _ = _model(physics_rate_hz=1000.0)
    assert m.opt.timestep == pytest.approx(1e-3)
    with pytest.raises(ValueError, match="physics_rate_hz"):
        fleet_mjcf(FLEET, physics_rate_hz=200.0)
    with pytest.raises(ValueError, match="arm_mode"):
        fleet_mjcf(FLEET, arm_mode="floppy")
    with pytest.raises(ValueError, match="pad"):
        fleet_mjcf(FLEET, n_uavs=3, pads=[(0, 0, 0)])


def test_motor_lag_makes_filtered_actuators():
    fleet = FleetConfig(count=1, uav=UAVConfig(motor_time_constant=0.03))
    m = mujoco.MjModel.from_xml_string(fleet_mjcf(fleet))
    assert m.na == 4
    np.testing.assert_allclose(m.actuator_dynprm[:4, 0], 0.03)


def test_extra_geoms_are_inserted():
    part = '<geom name="part" type="box" size="0.1 0.1 0.1" contype="0" conaffinity="0"/>'
    xml = fleet_mjcf(FLEET, n_uavs=1, extra_geoms=part)
    m = mujoco.MjModel.from_xml_string(xml)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "part") >= 0


@pytest.mark.parametrize("mode, tau", [("rigid", 0.0), ("passive", 0.03), ("actuated", 0.03)])
def test_the_collective_layout_applies_the_rotor_sites_wrench(mode, tau):
    """``rotor_wrench="collective"``: one thrust actuator per UAV at its body origin, commanded the
    rotors' clamped sum (``collective_thrust``), and each rotor's torque on the free joint give every
    degree of freedom the generalised force the four rotor sites give, to rounding, in any attitude,
    with motor lag the same filtered forces (the thrust's filter state the rotors' sum)."""
    from aerial_print_env.sim.mjcf import collective_thrust

    fleet = FleetConfig(count=3, uav=UAVConfig(motor_time_constant=tau))
    kw = dict(n_uavs=3, arm_mode=mode, contacts=False)
    worlds = [mujoco.MjModel.from_xml_string(fleet_mjcf(fleet, rotor_wrench=w, **kw)) for w in ("sites", "collective")]
    (ms, mc), rng = worlds, np.random.default_rng(4)
    ds, dc = mujoco.MjData(ms), mujoco.MjData(mc)
    idx_s, idx_c = FleetIndex.from_model(ms), FleetIndex.from_model(mc)
    assert np.all(idx_s.thrust == -1) and np.all(idx_c.thrust >= 0) and mc.nu == ms.nu + 3
    for d, m in ((ds, ms), (dc, mc)):
        mujoco.mj_resetDataKeyframe(m, d, 0)
    np.testing.assert_allclose(dc.ctrl[idx_c.thrust], ds.ctrl[idx_s.ctrl].sum(axis=1), rtol=1e-12)
    tmax = float(mc.actuator_ctrlrange[idx_c.ctrl[0, 0], 1])  # the rotors' range as the model holds it
    assert tmax == pytest.approx(fleet.uav.max_rotor_thrust, rel=1e-8)
    assert not mc.actuator_ctrllimited[idx_c.thrust].any()  # its command is a sum of clamped ones
    for _ in range(5):
        quat = Rotation.random(3, random_state=rng).as_quat()[:, [3, 0, 1, 2]]
        for d, idx in ((ds, idx_s), (dc, idx_c)):
            d.qpos[idx.qpos[:, 3:]] = quat
            d.qvel[idx.qvel] = rng.normal(size=idx.qvel.shape) if d is ds else ds.qvel[idx_s.qvel]
        cmd = rng.uniform(-0.2 * tmax, 1.2 * tmax, (3, 4))  # some outside [0, T_max]: MuJoCo clamps them
        ds.ctrl[idx_s.ctrl], dc.ctrl[idx_c.ctrl] = cmd, cmd
        collective_thrust(dc.ctrl, idx_c.ctrl.astype(np.int64), idx_c.thrust.astype(np.int64), tmax)
        np.testing.assert_allclose(dc.ctrl[idx_c.thrust], np.clip(cmd, 0, tmax).sum(axis=1), rtol=1e-12)
        if tau > 0:  # the motors' state: the thrust's filter holds the rotors' sum
            act = rng.uniform(0, tmax, (3, 4))
            ds.act[ms.actuator_actadr[idx_s.ctrl]] = act
            dc.act[mc.actuator_actadr[idx_c.ctrl]] = act
            dc.act[mc.actuator_actadr[idx_c.thrust]] = act.sum(axis=1)
        for d, m in ((ds, ms), (dc, mc)):
            mujoco.mj_forward(m, d)
        np.testing.assert_allclose(dc.qfrc_actuator, ds.qfrc_actuator, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(dc.qacc, ds.qacc, rtol=1e-10, atol=1e-10)
        if tau > 0:
            np.testing.assert_allclose(dc.act_dot[mc.actuator_actadr[idx_c.thrust]],
                                       ds.act_dot[ms.actuator_actadr[idx_s.ctrl]].sum(axis=1), rtol=1e-12, atol=1e-9)
    with pytest.raises(ValueError, match="rotor_wrench must be one of .* got 'jets'"):
        fleet_mjcf(fleet, rotor_wrench="jets")
