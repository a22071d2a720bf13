"""The fleet simulator: tank mass, wind, the passive arm, NaN handling, abandoned chunks."""

from __future__ import annotations

import numpy as np
import pytest

from aerial_print_env.config import ConfigError
from aerial_print_env.envs.assets import build_assets
from aerial_print_env.sim.aero import AE_ROTOR_DRAG
from aerial_print_env.sim.failures import Failure
from aerial_print_env.sim.mission import ChunkState, Phase
from aerial_print_env.sim.world import FleetSim, ideal_beads, rates

from .conftest import small_config


def make_sim(plan, tmp_path, **over) -> FleetSim:
    cfg = small_config(env={"cache_dir": str(tmp_path)}, **over)
    a = build_assets(cfg, plan)
    return FleetSim(cfg, a.graph, a.tracks, {c.id: c.mesh for c in plan.chunks})


def run_until(sim: FleetSim, cond, limit_s: float = 120.0) -> None:
    while not cond() and sim.time < limit_s and not sim.done:
        sim.step()


def test_rates_must_nest() -> None:
    from aerial_print_env.config import load_config

    assert rates(load_config()) == (pytest.approx(0.01), 5, 2)
    with pytest.raises(ConfigError, match="physics_rate_hz"):
        rates(load_config(overrides={"flight": {"physics_rate_hz": 750.0}}))


def test_state_matches_mujoco(plan, tmp_path) -> None:
    import mujoco

    sim = make_sim(plan, tmp_path, scenario={"arm_mode": "passive"})
    run_until(sim, lambda: sim.mission.phase[0] == Phase.APPROACH)
    for _ in range(20):
        sim.step()
    mujoco.mj_kinematics(sim.model, sim.data)
    np.testing.assert_allclose(sim.rot, sim.data.xmat[sim.index.body].reshape(-1, 3, 3), atol=1e-9)
    np.testing.assert_allclose(sim.nozzle, sim.data.site_xpos[sim.index.nozzle_site], atol=1e-9)


def test_tank_empties_as_it_prints(plan, tmp_path) -> None:
    sim = make_sim(plan, tmp_path)
    tank = sim.index.tank_body
    full = sim.model.body_mass[tank].copy()
    run_until(sim, lambda: sim.extruded[0] > 5e-6)
    fleet = sim.config.fleet
    expect = fleet.uav.tank_mass + fleet.extruder.density * (sim.capacity - sim.extruded)
    np.testing.assert_allclose(sim.model.body_mass[tank], expect, rtol=1e-12)
    assert sim.model.body_mass[tank][0] < full[0]
    assert sim.deposition.total_volume + sim.deposition.pending.sum() == pytest.approx(sim.extruded.sum())


@pytest.mark.parametrize("rotor_drag", [False, True])
def test_steady_wind_is_a_drag_force(plan, tmp_path, rotor_drag) -> None:
    sim = make_sim(plan, tmp_path, scenario={"wind": {"mean": [3.0, 0.0, 0.0]}, "aero": {"rotor_drag": rotor_drag}})
    run_until(sim, lambda: sim.mission.phase[0] == Phase.HOLD)
    sim.step()
    body = sim.index.body[0]
    f = sim.data.xfrc_applied[body, :3]
    rel = np.array([3.0, 0, 0]) - sim.vel[0]
    assert f[0] > 0
    # the force set for the last tick used the velocity read before it: the bluff-body drag, plus
    # (sim.aero, on by default) the rotor drag c sum sqrt(T_i) along the airspeed in the rotor plane
    expect = 0.5 * 1.225 * 0.08 * np.linalg.norm(rel) * rel
    if rotor_drag:
        z = sim.rot[0][:, 2]
        c = sim._aero_scalars[AE_ROTOR_DRAG]
        expect = expect + c * np.sqrt(sim.data.ctrl[sim.index.ctrl[0]]).sum() * (rel - (rel @ z) * z)
        assert np.linalg.norm(expect) > 3 * 0.5 * 1.225 * 0.08 * np.linalg.norm(rel) ** 2
    assert f == pytest.approx(expect, abs=0.05 * np.linalg.norm(expect))


@pytest.mark.slow
def test_passive_arm_swings_and_the_print_survives(plan, tmp_path) -> None:
    sim = make_sim(plan, tmp_path, scenario={"arm_mode": "passive"})
    assert np.all(sim.index.arm_qpos >= 0)
    angles = []
    run_until(sim, lambda: sim.mission.log[0].state == ChunkState.DONE or (angles.append(sim.arm_angle[0]) and False))
    assert sim.mission.log[0].state == ChunkState.DONE and not sim.failure.any()
    assert np.ptp(angles) > 1e-4  # it moved


def test_scenario_motor_lag_and_arm_reach_the_model(plan, tmp_path) -> None:
    import mujoco

    sim = make_sim(plan, tmp_path, scenario={"motor_time_constant": 0.03, "arm_mode": "passive"})
    acts = sim.index.ctrl.ravel()
    assert np.all(sim.model.actuator_dyntype[acts] == mujoco.mjtDyn.mjDYN_FILTER)
    np.testing.assert_allclose(sim.model.actuator_dynprm[acts, 0], 0.03)
    plain = make_sim(plan, tmp_path)
    assert np.all(plain.model.actuator_dyntype[plain.index.ctrl.ravel()] == mujoco.mjtDyn.mjDYN_NONE)
    assert np.all(plain.index.arm_qpos < 0)  # the fleet's own arm is rigid


def test_nan_state_ends_the_episode(plan, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working folder on this warning
    sim = make_sim(plan, tmp_path)
    run_until(sim, lambda: sim.mission.phase[0] == Phase.HOLD)
    sim.data.qvel[sim.index.qvel[0][0]] = np.nan
    sim.step()
    assert sim.nan_reason and sim.done
    with pytest.raises(RuntimeError, match="reset"):
        sim.step()


@pytest.mark.slow
def test_a_failed_uav_abandons_what_rests_on_its_chunk(plan, tmp_path) -> None:
    sim = make_sim(plan, tmp_path)
    run_until(sim, lambda: sim.mission.phase[0] == Phase.PRINT)
    # knock UAV 0 over mid-print
    q = sim.index.qpos[0]
    sim.data.qpos[q[3:7]] = [0.0, 1.0, 0.0, 0.0]
    failed = []
    for _ in range(sim.failure_every):  # failures are checked at 10 Hz
        failed += list(sim.step()["failed"])
    assert Failure(int(sim.failure[0])) == Failure.FLIP and failed == [0]
    # the failed UAV's pending material is laid (as a bead of this step, so it is scored); all is conserved
    dep = sim.deposition
    assert dep.pending[0] == 0.0 and not dep.extruding[0]
    assert dep.total_volume + dep.pending.sum() == pytest.approx(sim.extruded.sum())
    assert sim.mission.log[0].state == ChunkState.ABANDONED
    assert sim.mission.log[1].state == ChunkState.ABANDONED
    run_until(sim, lambda: sim.done, 200.0)
    assert sim.mission.phase[1] == Phase.FINISHED  # UAV 1 went home instead of waiting forever


def test_ideal_beads_follow_the_path(plan, tmp_path) -> None:
    a = build_assets(small_config(env={"cache_dir": str(tmp_path)}), plan)
    tp = a.toolpaths[0]
    centre, vol = ideal_beads(tp, 0.005)
    assert vol.sum() == pytest.approx(tp.total_volume)
    from aerial_print_env.sim.metrics import PathDistance

    assert PathDistance(tp, 0.01).distance(centre).max() < 1e-9


def test_lagged_motors_start_mid_print_in_trim(plan, tmp_path) -> None:
    """A UAV started mid-print holds its reference from the first tick: its lagged motors begin at
    the controller's command, not at the keyframe's pad-hover thrust."""
    dense = {"extruder": {"material": "custom", "material_density": 10000.0}}  # so the printed share changes the weight
    cfg = small_config(env={"cache_dir": str(tmp_path)}, scenario={"motor_time_constant": 0.03}, fleet=dense)
    a = build_assets(cfg, plan)
    sim = FleetSim(cfg, a.graph, a.tracks, {c.id: c.mesh for c in plan.chunks})
    cid = sim.chunk_ids[-1]
    u = sim.mission.slots[cid].uav
    row = len(sim.tracks[cid].rows) // 2
    done = {c: a.toolpaths[c] for c in sim.chunk_ids}  # lighter than at take-off
    sim.reset(0, print_start={u: (cid, row)}, prelaid=done)
    assert sim.material[u] < sim.capacity[u] - 1e-5
    ids = sim.index.ctrl[u]
    act = sim.data.act[sim.model.actuator_actadr[ids]]
    np.testing.assert_allclose(act, sim.data.ctrl[ids])
    weight = sim.controller.params.mass[u] * 9.81
    assert act.sum() == pytest.approx(weight, rel=0.01)
    worst = 0.0
    for _ in range(10):
        sim.step()
        worst = max(worst, float(np.linalg.norm(sim.nozzle[u] - sim.reference_nozzle()[u])))
    assert worst < 1e-3


def test_docked_uavs_sleep_and_wake_to_print(plan, tmp_path) -> None:
    """A UAV waiting on its pad sleeps in MuJoCo (no dynamics to pay for) and stays on its dock;
    it wakes when its mission releases it, and prints its chunk."""
    sim = make_sim(plan, tmp_path)
    last = max(sim.mission.slots.values(), key=lambda s: s.start_s)
    late, cid = int(last.uav), last.chunk_id
    tree = sim.model.body_treeid[sim.index.body[late]]
    dock = sim._dock_qpos[late].copy()
    slept = False
    while sim.mission.phase[late] in (Phase.DOCKED,) and sim.time < 60.0:
        sim.step()
        slept |= bool(sim.data.tree_asleep[tree] >= 0)
        np.testing.assert_allclose(sim.data.qpos[sim.index.qpos[late]], dock, atol=1e-9)
    assert slept
    sim.step()
    assert sim.data.tree_asleep[tree] < 0  # released: awake from its first step on
    run_until(sim, lambda: sim.mission.log[cid].state == ChunkState.DONE)
    assert sim.mission.log[cid].state == ChunkState.DONE and not sim.failure.any()


def test_actuated_arm_follows_a_tilted_tool_axis(plan, tmp_path) -> None:
    """The servo tracks the tracks' joint reference: the flown tool axis is the G-code's."""
    import math
    from dataclasses import replace

    from aerial_print_env.envs.reward import tool_axis_metrics
    from aerial_print_env.slicing import slice_chunk
    from aerial_print_env.sim.references import ARM_ANGLE, TOOL_AXIS

    cfg = small_config(env={"cache_dir": str(tmp_path)}, scenario={"arm_mode": "actuated"})
    axis = np.array([math.sin(0.5), 0.0, math.cos(0.5)])
    tps = {c.id: slice_chunk(c, cfg.slicer) for c in plan.chunks}
    tps = {cid: replace(tp, tool_axis=np.tile(axis, (len(tp), 1))) for cid, tp in tps.items()}
    a = build_assets(cfg, plan, toolpaths=tps)
    rows = a.tracks[0].rows
    ext = rows[:, 28] > 0.5
    np.testing.assert_allclose(rows[ext][:, TOOL_AXIS], np.tile(axis, (int(ext.sum()), 1)), atol=1e-6)
    assert abs(np.median(np.abs(rows[ext, ARM_ANGLE])) - 0.5) < 0.02
    sim = FleetSim(cfg, a.graph, a.tracks, {c.id: c.mesh for c in plan.chunks})
    assert np.all(sim.index.arm_ctrl >= 0)
    angles = []
    run_until(sim, lambda: sim.mission.log[0].state == ChunkState.DONE or (angles.append(abs(sim.arm_angle[0]))
                                                                           and False))
    assert sim.mission.log[0].state == ChunkState.DONE and not sim.failure.any()
    assert max(angles) > 0.45  # the joint turned onto the axis
    m = tool_axis_metrics(sim)
    assert 0 < m["tool_axis_rms_deg"] < 1.5 and m["tool_axis_max_deg"] < 5.0


def test_the_site_holds_the_pads() -> None:
    """Pads farther out than the scenario's site radius widen the site, so no UAV leaves it on take-off."""
    import numpy as np

    from aerial_print_env.config import load_config
    from aerial_print_env.sim.world import site_for_pads

    cfg = load_config(None, {"scenario": {"failure": {"site_radius": 8.0}}})
    near = np.array([[1.5, 0.0, 0.0], [0.0, -1.5, 0.0]])
    assert site_for_pads(cfg, near).site_radius == 8.0
    far = np.array([[15.0, 0.0, 0.0], [0.0, -15.0, 0.0]])
    widened = site_for_pads(cfg, far)
    assert widened.site_radius == pytest.approx(15.0 + 2 * cfg.fleet.uav.size + 1.0)
    assert widened.ceiling == cfg.scenario.failure.ceiling
    # a large fleet's staggered cruise altitudes raise the ceiling above them (the shelter's 64 UAVs)
    assert site_for_pads(cfg, near, cruise_top=5.0).ceiling == cfg.scenario.failure.ceiling
    high = site_for_pads(cfg, near, cruise_top=40.0)
    assert high.ceiling == pytest.approx(40.0 + 2 * cfg.fleet.uav.size + 1.0) and high.site_radius == 8.0


def test_no_uav_leaves_the_site_at_its_cruise_altitude(plan, tmp_path) -> None:
    """Every UAV's cruise altitude lies below the simulator's ceiling, however many UAVs stagger."""
    cfg = small_config(env={"cache_dir": str(tmp_path)}, fleet={"count": 2},
                       scenario={"failure": {"ceiling": 0.5}})
    a = build_assets(cfg, plan)
    sim = FleetSim(cfg, a.graph, a.tracks)
    assert sim.mission.cruise_z.max() + cfg.fleet.uav.size < sim.failure_config.ceiling


def _flip_the_holding_uav(sim: FleetSim) -> None:
    """Once chunk 0 is done UAV 1 takes off for chunk 1 (it waited on its pad) and reaches its cruise
    altitude over its pad, while UAV 0 flies home: turn UAV 1 over there."""
    run_until(sim, lambda: sim.mission.phase[1] == Phase.HOLD)
    assert sim.mission.log[0].state == ChunkState.DONE and sim.pos[1, 2] > 1.5
    sim.data.qpos[sim.index.qpos[1][3:7]] = [0.0, 1.0, 0.0, 0.0]


def test_a_wreck_falls_and_lies_on_the_ground_while_the_others_fly(plan, tmp_path) -> None:
    from aerial_print_env.sim.failures import _spheres

    sim = make_sim(plan, tmp_path)
    sim.reset(7)
    _flip_the_holding_uav(sim)
    height = float(sim.pos[1, 2])
    run_until(sim, lambda: sim.failure[1] != Failure.NONE)
    assert Failure(int(sim.failure[1])) == Failure.FLIP and sim.falling[1]
    t_fail = sim.time
    run_until(sim, lambda: not sim.falling[1])
    assert sim.failure[0] == Failure.NONE  # it came down while UAV 0 flew on
    # a free fall from its height, give or take a policy step and the check's period
    assert sim.time - t_fail == pytest.approx((2 * (height - 0.6) / 9.81) ** 0.5, abs=0.2)
    for _ in range(25):
        sim.step()
    # at rest on the ground, turned over on its rotor discs, where it fell (over its pad)
    assert np.linalg.norm(sim.vel[1]) < 0.2 and sim.pos[1, :2] == pytest.approx([-1.2, 0.0], abs=0.05)
    assert sim.rot[1][2, 2] == pytest.approx(-1.0)
    centre, radius = _spheres(sim.shape, sim.pos[1:2], sim.rot[1:2], sim.nozzle[1:2])
    assert (centre[0, :, 2] - radius).min() == pytest.approx(0.0, abs=2e-3)
    run_until(sim, lambda: sim.done, 200.0)
    assert not sim.nan_reason and sim.failure[0] == Failure.NONE
    assert sim.mission.log[0].state == ChunkState.DONE and sim.mission.log[1].state == ChunkState.ABANDONED
    assert sim.mission.phase[0] == Phase.FINISHED
    assert sim.pos[1] == pytest.approx(sim.pinned_qpos[1][:3], abs=2e-3)  # it stayed where it lay


def test_a_wreck_is_reproducible_by_seed(plan, tmp_path) -> None:
    out = []
    for _ in range(2):
        sim = make_sim(plan, tmp_path, scenario={"noise": {"position_std": 0.002, "velocity_std": 0.01}})
        sim.reset(11)
        _flip_the_holding_uav(sim)
        run_until(sim, lambda: not sim.falling[1])
        out.append((sim.pinned_qpos.copy(), sim.failure_time.copy(), sim.deposition.centre.copy()))
    for a, b in zip(*out):
        np.testing.assert_array_equal(a, b)


def test_flying_into_a_docked_uav_is_a_collision_naming_it(plan, tmp_path) -> None:
    """On its way home UAV 1 is steered (a position residual) onto UAV 0's pad, where UAV 0 sits
    docked, its print done: UAV 1 fails with HIT_UAV naming UAV 0; UAV 0 is untouched."""
    sim = make_sim(plan, tmp_path)
    sim.reset(3)
    res, t0 = np.zeros((2, 3)), None
    while not sim.done and sim.time < 120.0 and sim.failure[1] == Failure.NONE:
        if sim.mission.phase[1] == Phase.RETURN:
            t0 = sim.time if t0 is None else t0
            res[1, 0] = min(2.4, 2.4 * (sim.time - t0) / 4.0)  # the pads are 2.4 m apart
        sim.step(residual_pos=res)
    assert sim.mission.phase[0] == Phase.FINISHED and sim.failure[0] == Failure.NONE
    assert Failure(int(sim.failure[1])) == Failure.HIT_UAV and sim.failure_other[1] == 0
    assert np.linalg.norm(sim.pos[1, :2] - sim.mission.docks[0, :2]) < 1.2
    assert sim.pos[0] == pytest.approx(sim.mission.docks[0], abs=2e-3)


def test_reference_rows_are_gathered_once_per_tick_and_track(plan, tmp_path) -> None:
    """``reference_rows`` keeps one gather per tick and track state: the same array when asked
    again, a fresh one after a step, a phase change (new track) or a reset, always the pool's rows."""
    sim = make_sim(plan, tmp_path)
    first = sim.reference_rows()
    assert sim.reference_rows() is first
    changes = 0
    while sim.time < 20.0 and not sim.done:
        before = sim.mission.track.copy()
        sim.step()
        rows = sim.reference_rows()
        np.testing.assert_array_equal(rows, sim._gather(sim.tick))
        changes += not np.array_equal(before, sim.mission.track)
    assert changes  # the tracks changed on the way (take-off, approach, print)
    sim.reset(0)
    np.testing.assert_array_equal(sim.reference_rows(), sim._gather(0))


def test_a_uav_waits_on_its_pad_not_in_the_air_over_the_print(plan, tmp_path) -> None:
    """UAV 1's chunk rests on UAV 0's: it stays docked (its wake would blow on UAV 0 printing below)
    until chunk 0 will be done by the time it gets there, so it hovers only moments before its approach."""
    sim = make_sim(plan, tmp_path)
    sim.reset(0)
    held, docked_while_printing = 0.0, 0.0
    while not sim.done and sim.time < 300.0:
        sim.step()
        if sim.mission.phase[1] == Phase.HOLD:
            held += sim.step_dt
        if sim.mission.phase[1] == Phase.DOCKED and sim.mission.phase[0] == Phase.PRINT:
            docked_while_printing += sim.step_dt
    assert sim.mission.log[1].state == ChunkState.DONE
    assert docked_while_printing > 5.0  # it did wait, on the ground
    assert held < 3.0, f"UAV 1 hovered {held:.1f} s before its chunk was free"
