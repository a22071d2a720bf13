"""MJCF for a fleet of printing quadrotors, generated from the fleet config (never downloaded).

API (stable; the fleet simulator builds on it)::

    xml = fleet_mjcf(fleet, n_uavs=None, pads=None, physics_rate_hz=500.0, arm_mode=None,
                     material_m3=None, extra_geoms="", extra_assets="", collide_uavs=False,
                     contacts=True, rotor_wrench="sites")
    model = mujoco.MjModel.from_xml_string(xml)
    idx = FleetIndex.from_model(model, n)     # per-UAV address arrays for vectorised access
    tank = TankMass(model, idx, fleet)        # tank.set(material_m3 (N,)): the tanks empty
    collective_thrust(data.ctrl, rotors, thrust, t_max)  # rotor_wrench="collective": after each ctrl write

One model holds every UAV. Names, for UAV ``i``:

- body ``uav_{i}``: free joint ``uav_{i}_root``; explicit ``inertial`` (the airframe's mass and
  diagonal inertia at the body origin, so geoms add no mass); a collision box (the frame) and
  visual rotor discs.
- sites ``uav_{i}_rotor_{k}`` (k = 0..3) in the rotor plane (layout and spin directions as in
  :mod:`aerial_print_env.flight.allocation`), each driving the actuator ``uav_{i}_rotor_{k}``: a
  motor with thrust along the site z axis and ``gear = (0, 0, 1, 0, 0, spin * kappa)`` so one
  unit of control is one newton plus its yaw reaction torque; ``ctrlrange = [0, T_max]``.
  With ``motor_time_constant > 0`` the actuator is a first-order filter (motor lag).
  ``rotor_wrench="collective"`` lays the same wrench out for MuJoCo more cheaply: each
  ``uav_{i}_rotor_{k}`` acts on the free joint ``uav_{i}_root`` with the rotor's body-frame torque
  alone (``gear = (0, 0, 0, y_k, -x_k, spin * kappa)``: its thrust's moment about the body origin
  plus its yaw reaction), and one more actuator ``uav_{i}_thrust`` at the site ``uav_{i}_thrust``
  (the body origin) pushes along the body z axis with the rotors' summed thrust, which its caller
  writes into its ``ctrl`` (:func:`collective_thrust`, each rotor's command clamped to the rotors'
  ``ctrlrange`` as MuJoCo clamps it; the same motor lag). The same forces and torques (to
  rounding), but MuJoCo's site transmission costs site actuators x degrees of freedom, so a world
  of many UAVs steps faster: one site actuator per UAV, not four (``benchmarks/mujoco_share.py``).
  The batched vector env's world uses it; the others keep a site per rotor.
- body ``uav_{i}_tank``: welded at the body origin, mass = empty tank + density * material,
  inertia of a solid cylinder (:func:`aerial_print_env.flight.params.tank_inertia`); see
  :class:`TankMass` for how it empties at run time.
- body ``uav_{i}_arm`` at (0, 0, -l_ex): the arm link and extruder, a point-like mass at the
  nozzle end (0, 0, -l_g); site ``uav_{i}_nozzle`` at the tip. Its hinge joint ``uav_{i}_arm``
  about the body y axis exists in ``passive`` mode (spring to the tilt, damper: it swings) and
  ``actuated`` mode (plus a position servo ``uav_{i}_arm_servo`` driven to ``ctrl``: the tilt in
  the keyframe; the simulators write the reference's joint command there, see
  :func:`aerial_print_env.flight.arm.servo_command`);
  in ``rigid`` mode there is no joint and the link is fixed at the tilt.
- world: ``ground`` plane (the only thing UAVs collide with, unless ``collide_uavs``), visual
  ``pad_{i}`` discs, a light; ``extra_geoms`` (XML) is inserted into the worldbody.
  ``contacts=False`` switches MuJoCo's collision detection off altogether (``<flag
  contact="disable"/>``): the fleet simulator detects ground, UAV and part hits geometrically
  (:mod:`aerial_print_env.sim.failures`) and freezes a UAV that hit something, so the contact
  pipeline (a third of an 8-UAV step) would only cost time.

Keyframe ``hover``: every UAV level above its pad with the nozzle TAKEOFF_CLEARANCE above it,
the arm at its tilt, rotors at the hover thrust. Physics at ``physics_rate_hz`` (>= 500 Hz);
integrator from :func:`integrator_for`: ``Euler`` (MuJoCo's semi-implicit Euler, which
integrates the passive arm's joint damper implicitly) for rigid and passive arms,
``implicitfast`` for the actuated arm (its servo's velocity gain is integrated implicitly).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numba import njit

from ..config.env import ROTOR_WRENCHES
from ..config.fleet import FleetConfig
from ..flight.allocation import ROTOR_SPIN, rotor_positions
from ..flight.arm import servo_gains
from ..flight.kinematics import arm_vector
from ..flight.params import GRAVITY, VehicleParams, tank_dimensions, tank_inertia
from ..flight.trajectory import TAKEOFF_CLEARANCE

MIN_PHYSICS_RATE_HZ = 500.0


def integrator_for(arm_mode: str) -> str:
    """MuJoCo's integrator for an arm mode: semi-implicit Euler (joint damping implicit, the
    cheapest step) unless the arm servo's velocity gain needs ``implicitfast``."""
    return "implicitfast" if arm_mode == "actuated" else "Euler"
ARM_MODES = ("rigid", "passive", "actuated")


def _f(x: float) -> str:
    return f"{x:.9g}"


def _v(xs: "np.ndarray | tuple[float, ...] | list[float]") -> str:
    return " ".join(_f(float(x)) for x in xs)


def start_height(fleet: FleetConfig) -> float:
    """Body-origin height of the hover keyframe above a pad, m."""
    r = arm_vector(fleet.arm.tilt, fleet.arm.length_to_joint, fleet.arm.length_to_nozzle)
    return TAKEOFF_CLEARANCE - float(r[2])


def _uav_xml(i: int, fleet: FleetConfig, pos: np.ndarray, mode: str, material_m3: float,
             capacity_m3: float, uav_affinity: int, rotor_wrench: str = "sites") -> tuple[str, str]:
    """The body tree and the actuators of UAV ``i``."""
    u, arm, ext = fleet.uav, fleet.arm, fleet.extruder
    name = f"uav_{i}"
    rp = rotor_positions(u.rotor_arm)
    m_tank = u.tank_mass + ext.density * material_m3
    i_tank = tank_inertia(max(m_tank, 1e-6), capacity_m3)
    r_t, h_t = tank_dimensions(capacity_m3)
    coll = f'contype="2" conaffinity="{uav_affinity}"'
    vis = 'contype="0" conaffinity="0" group="1"'
    half = u.rotor_arm / math.sqrt(2.0)
    lines = [
        f'<body name="{name}" pos="{_v(pos)}">',
        f'  <freejoint name="{name}_root"/>',
        f'  <inertial pos="0 0 0" mass="{_f(u.mass)}" diaginertia="{_v(u.inertia)}"/>',
        *([f'  <site name="{name}_thrust" pos="0 0 0" size="0.005"/>'] if rotor_wrench == "collective" else []),
        f'  <geom name="{name}_frame" type="box" size="{_f(half)} {_f(half)} 0.02" {coll} rgba="0.2 0.2 0.25 1"/>',
    ]
    for k in range(4):
        lines.append(f'  <site name="{name}_rotor_{k}" pos="{_v(rp[k] + [0, 0, 0.03])}" size="0.01"/>')
        lines.append(f'  <geom name="{name}_prop_{k}" type="cylinder" pos="{_v(rp[k] + [0, 0, 0.035])}"'
                     f' size="{_f(u.rotor_radius)} 0.002" {vis} rgba="0.6 0.6 0.7 0.35"/>')
    lines += [
        f'  <body name="{name}_tank" pos="0 0 0">',
        f'    <inertial pos="0 0 0" mass="{_f(max(m_tank, 1e-6))}" diaginertia="{_v(i_tank)}"/>',
        f'    <geom name="{name}_tank" type="cylinder" size="{_f(r_t)} {_f(h_t / 2)}" {vis} rgba="0.8 0.5 0.2 0.6"/>',
        '  </body>',
    ]
    l_ex, l_g = arm.length_to_joint, arm.length_to_nozzle
    euler = f' euler="0 {_f(arm.tilt)} 0"' if mode == "rigid" else ""
    lines.append(f'  <body name="{name}_arm" pos="0 0 {_f(-l_ex)}"{euler}>')
    if mode != "rigid":
        damping = arm.damping
        stiff = arm.stiffness if mode == "passive" else 0.0
        lines.append(f'    <joint name="{name}_arm" type="hinge" axis="0 1 0" stiffness="{_f(stiff)}"'
                     f' springref="{_f(arm.tilt)}" damping="{_f(damping)}" range="-1.5708 1.5708"/>')
    arm_mass = max(arm.mass, 1e-6)
    i_pt = arm_mass * 0.02 ** 2  # a 2 cm radius of gyration around the extruder's own axes
    lines += [
        f'    <inertial pos="0 0 {_f(-l_g)}" mass="{_f(arm_mass)}" diaginertia="{_v([i_pt] * 3)}"/>',
        f'    <geom name="{name}_link" type="capsule" fromto="0 0 {_f(l_ex)} 0 0 {_f(-l_g + 0.02)}"'
        f' size="0.008" {vis} rgba="0.3 0.3 0.3 1"/>',
        f'    <geom name="{name}_head" type="sphere" pos="0 0 {_f(-l_g + 0.01)}" size="0.015" {coll}'
        ' rgba="0.9 0.1 0.1 1"/>',
        f'    <site name="{name}_nozzle" pos="0 0 {_f(-l_g)}" size="0.006" rgba="1 1 0 1"/>',
        '  </body>',
        '</body>',
    ]
    acts = []
    tau = u.motor_time_constant

    def motor(label: str, target: str, gear: str, t_max: float | None) -> str:
        rng = f'ctrlrange="0 {_f(t_max)}"' if t_max is not None else 'ctrllimited="false"'
        if tau > 0:
            return (f'<general name="{label}" {target} gear="{gear}" {rng}'
                    f' dyntype="filter" dynprm="{_f(tau)}" gaintype="fixed" gainprm="1" biastype="none"/>')
        return f'<motor name="{label}" {target} gear="{gear}" {rng}/>'

    for k in range(4):
        yaw = _f(ROTOR_SPIN[k] * u.torque_coefficient)
        if rotor_wrench == "collective":  # its thrust's moment about the body origin (r x T z), and yaw, body frame
            gear, target = f"0 0 0 {_f(rp[k][1])} {_f(-rp[k][0])} {yaw}", f'joint="{name}_root"'
        else:
            gear, target = f"0 0 1 0 0 {yaw}", f'site="{name}_rotor_{k}"'
        acts.append(motor(f"{name}_rotor_{k}", target, gear, u.max_rotor_thrust))
    if rotor_wrench == "collective":
        # its command is a sum of commands clamped to the rotors' range already (collective_thrust)
        acts.append(motor(f"{name}_thrust", f'site="{name}_thrust"', "0 0 1 0 0 0", None))
    if mode == "actuated":
        _, kv = servo_gains(arm)  # damping ratio 0.7 about the hinge
        acts.append(f'<position name="{name}_arm_servo" joint="{name}_arm" kp="{_f(arm.servo_kp)}"'
                    f' kv="{_f(kv)}" ctrlrange="-1.5708 1.5708"/>')
    return "\n".join(lines), "\n".join(acts)


def fleet_mjcf(fleet: FleetConfig, *, n_uavs: int | None = None,
               pads: "np.ndarray | list | tuple | None" = None, physics_rate_hz: float = 500.0,
               arm_mode: str | None = None, material_m3: "np.ndarray | float | None" = None,
               extra_geoms: str = "", extra_assets: str = "", collide_uavs: bool = False,
               contacts: bool = True, rotor_wrench: str = "sites") -> str:
    """One MJCF document with ``n_uavs`` (default ``fleet.count``) UAVs on their pads
    (``contacts=False``: MuJoCo's collision detection off; ``rotor_wrench``: a site per rotor, or
    the collective thrust and the rotors' torques; see the module docstring)."""
    if rotor_wrench not in ROTOR_WRENCHES:
        raise ValueError(f"rotor_wrench must be one of {list(ROTOR_WRENCHES)}, got {rotor_wrench!r}")
    n = fleet.count if n_uavs is None else int(n_uavs)
    if n < 1:
        raise ValueError(f"n_uavs must be >= 1, got {n}")
    if not (math.isfinite(physics_rate_hz) and physics_rate_hz >= MIN_PHYSICS_RATE_HZ):
        raise ValueError(f"physics_rate_hz must be >= {MIN_PHYSICS_RATE_HZ:g}, got {physics_rate_hz!r}")
    mode = fleet.arm.mode if arm_mode is None else arm_mode
    if mode not in ARM_MODES:
        raise ValueError(f"arm_mode must be one of {list(ARM_MODES)}, got {mode!r}")
    pad_xyz = np.array(fleet.pad_positions() if pads is None else pads, float).reshape(-1, 3)
    if len(pad_xyz) < n:
        raise ValueError(f"need a pad per UAV: {n} UAVs, {len(pad_xyz)} pads")
    caps = np.array([fleet.capacities_m3[i % len(fleet.capacities_m3)] for i in range(n)])
    mat = caps if material_m3 is None else np.broadcast_to(np.asarray(material_m3, float), (n,))
    if np.any(mat < 0) or np.any(mat > caps * (1 + 1e-9)):
        raise ValueError(f"material_m3 must be within [0, capacity], got {mat}")
    z0 = start_height(fleet)
    bodies, acts, keys_q, keys_c = [], [], [], []
    # the fleet's thrust-to-weight at full tank was checked when its config was made
    # (FleetConfig.min_thrust_to_weight): the one check
    params = VehicleParams.from_fleet(fleet, material_m3=mat, n=n)
    hover = params.mass * GRAVITY / 4.0
    integrator = integrator_for(mode)
    for i in range(n):
        pos = pad_xyz[i] + np.array([0.0, 0.0, z0])
        b, a = _uav_xml(i, fleet, pos, mode, float(mat[i]), float(caps[i]), 3 if collide_uavs else 1, rotor_wrench)
        bodies.append(b)
        acts.append(a)
        keys_q += [*pos, 1.0, 0.0, 0.0, 0.0] + ([fleet.arm.tilt] if mode != "rigid" else [])
        h = _f(hover[i])  # each rotor's command as written; the thrust's their sum as collective_thrust adds it
        total = 0.0
        for _ in range(4):
            total += float(h)
        keys_c += ([h] * 4 + ([repr(total)] if rotor_wrench == "collective" else [])  # repr: read back exactly
                   + ([_f(fleet.arm.tilt)] if mode == "actuated" else []))
    pads_xml = "\n".join(
        f'<geom name="pad_{i}" type="cylinder" pos="{_v(pad_xyz[i] + [0, 0, 0.002])}" size="0.25 0.002"'
        ' contype="0" conaffinity="0" rgba="0.2 0.5 0.9 0.5"/>' for i in range(n))
    return f"""<mujoco model="aerial_print_fleet">
<compiler angle="radian" autolimits="true"/>
<option timestep="{_f(1.0 / physics_rate_hz)}" gravity="0 0 {_f(-GRAVITY)}" integrator="{integrator}">
<flag contact="{'enable' if contacts else 'disable'}"/></option>
<visual><global offwidth="1280" offheight="720"/><quality shadowsize="2048"/></visual>
<asset>
<texture name="grid" type="2d" builtin="checker" width="512" height="512" rgb1="0.82 0.82 0.8" rgb2="0.72 0.72 0.7"/>
<material name="grid" texture="grid" texrepeat="8 8" reflectance="0.05"/>
{extra_assets}
</asset>
<worldbody>
<light name="sun" pos="0 0 6" dir="0 0 -1" directional="true"/>
<geom name="ground" type="plane" size="0 0 0.05" material="grid" contype="1" conaffinity="3"/>
{pads_xml}
{extra_geoms}
{chr(10).join(bodies)}
</worldbody>
<actuator>
{chr(10).join(acts)}
</actuator>
<keyframe><key name="hover" qpos="{_v(keys_q)}" ctrl="{' '.join(keys_c)}"/></keyframe>
</mujoco>
"""


@dataclass(frozen=True, eq=False)
class FleetIndex:
    """Per-UAV addresses into a fleet model, as (N, ...) integer arrays for fancy indexing:
    ``body`` (N,), ``qpos`` (N, 7) free-joint position+quaternion, ``qvel`` (N, 6) linear
    (world) + angular (body frame) velocity, ``ctrl`` (N, 4) rotor actuators, ``thrust`` (N,) the
    collective thrust actuator (``rotor_wrench="collective"``; -1 where absent), ``arm_qpos``,
    ``arm_qvel``, ``arm_ctrl`` (N,) (-1 where absent), ``nozzle_site``, ``tank_body`` (N,)."""

    body: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    arm_qpos: np.ndarray
    arm_qvel: np.ndarray
    arm_ctrl: np.ndarray
    nozzle_site: np.ndarray
    tank_body: np.ndarray
    thrust: np.ndarray

    @property
    def n(self) -> int:
        return len(self.body)

    @classmethod
    def from_model(cls, model: mujoco.MjModel, n: int | None = None) -> "FleetIndex":
        """Look every UAV's elements up by name (``n`` default: every ``uav_{i}`` body)."""
        def nid(kind: mujoco.mjtObj, name: str) -> int:
            return mujoco.mj_name2id(model, kind, name)

        if n is None:
            n = 0
            while nid(mujoco.mjtObj.mjOBJ_BODY, f"uav_{n}") >= 0:
                n += 1
        rows = {k: [] for k in ("body", "qpos", "qvel", "ctrl", "arm_qpos", "arm_qvel", "arm_ctrl",
                                "nozzle_site", "tank_body", "thrust")}
        for i in range(n):
            b = nid(mujoco.mjtObj.mjOBJ_BODY, f"uav_{i}")
            if b < 0:
                raise ValueError(f"the model has no body 'uav_{i}'")
            j = nid(mujoco.mjtObj.mjOBJ_JOINT, f"uav_{i}_root")
            rows["body"].append(b)
            rows["qpos"].append(model.jnt_qposadr[j] + np.arange(7))
            rows["qvel"].append(model.jnt_dofadr[j] + np.arange(6))
            rows["ctrl"].append([nid(mujoco.mjtObj.mjOBJ_ACTUATOR, f"uav_{i}_rotor_{k}") for k in range(4)])
            rows["thrust"].append(nid(mujoco.mjtObj.mjOBJ_ACTUATOR, f"uav_{i}_thrust"))
            ja = nid(mujoco.mjtObj.mjOBJ_JOINT, f"uav_{i}_arm")
            rows["arm_qpos"].append(model.jnt_qposadr[ja] if ja >= 0 else -1)
            rows["arm_qvel"].append(model.jnt_dofadr[ja] if ja >= 0 else -1)
            rows["arm_ctrl"].append(nid(mujoco.mjtObj.mjOBJ_ACTUATOR, f"uav_{i}_arm_servo"))
            rows["nozzle_site"].append(nid(mujoco.mjtObj.mjOBJ_SITE, f"uav_{i}_nozzle"))
            rows["tank_body"].append(nid(mujoco.mjtObj.mjOBJ_BODY, f"uav_{i}_tank"))
        return cls(**{k: np.asarray(v, dtype=int) for k, v in rows.items()})


@njit("void(float64[:], int64[:, :], int64[:], float64)", cache=True, nogil=True)
def collective_thrust(ctrl, rotors, thrust, t_max):  # noqa: ANN001, ANN201
    """``rotor_wrench="collective"``: each UAV's thrust actuator ``thrust`` (N,) commands the sum of
    its rotors' commands ``ctrl[rotors]`` (N, 4), each clamped to [0, ``t_max``] (the rotors'
    ``ctrlrange`` in the model) as MuJoCo clamps it (a NaN command is NaN for both), added in order."""
    for i in range(rotors.shape[0]):
        total = 0.0
        for k in range(rotors.shape[1]):
            c = ctrl[rotors[i, k]]
            total += min(max(c, 0.0), t_max) if c == c else c
        ctrl[thrust[i]] = total


class TankMass:
    """Keeps each tank body's mass equal to the empty tank plus the material left.

    Method: write ``model.body_mass`` and ``model.body_inertia`` of the ``uav_{i}_tank`` bodies
    (MuJoCo's dynamics read them at every step, so the change acts at once) and, when any tank
    changed by more than ``setconst_fraction`` of its mass since the last time, call
    ``mj_setConst`` on a scratch ``MjData`` (it refreshes the derived constants such as subtree
    masses and inverse weights without touching the simulation's own ``MjData``)."""

    def __init__(self, model: mujoco.MjModel, index: FleetIndex, fleet: FleetConfig,
                 setconst_fraction: float = 0.02) -> None:
        self.model = model
        self.index = index
        self.density = fleet.extruder.density
        self.empty = fleet.uav.tank_mass
        n = index.n
        self.capacity = np.array([fleet.capacities_m3[i % len(fleet.capacities_m3)] for i in range(n)])
        self._scratch = mujoco.MjData(model)
        self._fraction = setconst_fraction
        self._last = model.body_mass[index.tank_body].copy()
        self._inertia_per_kg = tank_inertia(np.ones(n), self.capacity)  # (N, 3), scales with mass
        self._tank_body = np.ascontiguousarray(index.tank_body, dtype=np.int64)
        self.capacity = self.capacity.astype(np.float64)
        # the model's arrays and the constants every update passes (views live as long as the model)
        self._body_mass, self._body_inertia = model.body_mass, model.body_inertia
        self._constants = (float(self.empty), float(self.density), float(self._fraction))

    def mass(self, material_m3: np.ndarray) -> np.ndarray:
        return self.empty + self.density * np.asarray(material_m3, float)

    def set(self, material_m3: np.ndarray) -> np.ndarray:
        """Set the tanks to hold ``material_m3`` (N,); returns the tank masses (N,)."""
        mat = np.ascontiguousarray(material_m3, dtype=np.float64).reshape(-1)
        if mat.shape != self.capacity.shape:
            raise ValueError(f"tank material needs one value per UAV ({len(self.capacity)}), got {mat.shape}")
        m = np.empty(len(mat))
        empty, density, fraction = self._constants
        status = tank_masses(mat, self.capacity, empty, density, self._inertia_per_kg, self._body_mass,
                             self._body_inertia, self._tank_body, self._last, fraction, m)
        if status < 0:
            raise ValueError(f"tank material must be finite and within [0, capacity], got {mat}")
        if status:
            mujoco.mj_setConst(self.model, self._scratch)
            self._last = m.copy()
        return m


@njit("int64(float64[:], float64[:], float64, float64, float64[:, :], float64[:], float64[:, :], int64[:],"
      " float64[:], float64, float64[:])", cache=True, nogil=True)
def tank_masses(material, capacity, empty, density, inertia_per_kg, body_mass, body_inertia, tank_body, last,  # noqa: ANN001, ANN201
                fraction, mass):  # noqa: ANN001
    """Tank masses (empty + density * material, at least 1e-6 kg) into ``mass`` and into the
    model's ``body_mass``/``body_inertia`` rows of the tank bodies. Returns -1 (nothing written)
    when a material is non-finite, below 0 or above its capacity; 1 when some tank changed by
    more than ``fraction`` of its ``last`` mass (derived constants need refreshing); else 0."""
    n = material.shape[0]
    for i in range(n):
        x = material[i]
        if not math.isfinite(x) or x < -1e-12 or x - capacity[i] * (1 + 1e-9) > 0:
            return -1
    changed = 0
    for i in range(n):
        m = max(empty + density * max(material[i], 0.0), 1e-6)
        mass[i] = m
        b = tank_body[i]
        body_mass[b] = m
        for j in range(3):
            body_inertia[b, j] = m * inertia_per_kg[i, j]
        if abs(m - last[i]) - fraction * last[i] > 0:
            changed = 1
    return changed
