"""The simulator's compiled helpers against the plain numpy / MuJoCo computations they replace."""

from __future__ import annotations

import mujoco
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from aerial_print_env.envs.assets import build_assets
from aerial_print_env.flight.controller import SE3Controller
from aerial_print_env.flight.kernel import O_THRUSTS, OUT_WIDTH
from aerial_print_env.flight.params import VehicleParams
from aerial_print_env.flight.state import FleetState
from aerial_print_env.sim import kernels as K
from aerial_print_env.sim import references as R
from aerial_print_env.sim.mission import Phase
from aerial_print_env.sim.world import FleetSim

from .conftest import small_config


def test_pool_columns_match_the_track_layout() -> None:
    names = list(R.COLUMNS)
    assert names.index("position") == 0 and names.index("velocity") == 1 and names.index("acceleration") == 2
    assert 3 * names.index("omega_d") == 15 and 3 * names.index("domega_d") == 18
    assert K._POOL_YAW == R.REF_YAW and K._POOL_FLOW == R.FLOW


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2 ** 32 - 1))
def test_state_readout_equals_mujoco_conversions(seed) -> None:
    rng = np.random.default_rng(seed)
    n = 3
    qpos, qvel = rng.normal(size=7 * n + 2), rng.normal(size=6 * n + 2)
    qadr, vadr = np.arange(n) * 7, np.arange(n) * 6
    for a in qadr:
        qpos[a + 3: a + 7] /= np.linalg.norm(qpos[a + 3: a + 7])
    qpos[qadr[0] + 3: qadr[0] + 7] = (1.0, 0.0, 0.0, 0.0)  # the identity shortcut
    arm_q, arm_v = np.array([7 * n, -1, 7 * n + 1]), np.array([6 * n, -1, 6 * n + 1])
    out = np.empty((n, K.STATE_WIDTH))
    K.read_fleet(qpos, qvel, qadr, vadr, arm_q, arm_v, 0.2, 0.1, 0.3, out)
    for i in range(n):
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, qpos[qadr[i] + 3: qadr[i] + 7])
        np.testing.assert_allclose(out[i, K.S_ROT], mat, atol=1e-15)
        th = qpos[arm_q[i]] if arm_q[i] >= 0 else 0.2
        arm = np.array([-0.3 * np.sin(th), 0.0, -0.1 - 0.3 * np.cos(th)])
        np.testing.assert_allclose(out[i, K.S_NOZZLE], qpos[qadr[i]: qadr[i] + 3] + mat.reshape(3, 3) @ arm,
                                   atol=1e-14)
        assert out[i, K.S_ARM] == th and out[i, K.S_ARM_RATE] == (qvel[arm_v[i]] if arm_v[i] >= 0 else 0.0)


def _sim(plan, tmp_path, **over) -> FleetSim:
    cfg = small_config(env={"cache_dir": str(tmp_path)}, **over)
    a = build_assets(cfg, plan)
    return FleetSim(cfg, a.graph, a.tracks, {c.id: c.mesh for c in plan.chunks})


def test_control_tick_equals_the_public_controller_path(plan, tmp_path) -> None:
    sim = _sim(plan, tmp_path, scenario={"wind": {"mean": [1.0, -0.5, 0.0]}})
    while sim.mission.phase[0] != Phase.PRINT and sim.time < 60.0:
        sim.step()
    rng = np.random.default_rng(1)
    n = sim.n
    res_acc, res_pos = rng.normal(size=(n, 3)) * 0.3, rng.normal(size=(n, 3)) * 0.01
    alive = np.array([True] + [False] * (n - 1))
    pinned = ~alive
    params = VehicleParams.from_fleet(sim.config.fleet, material_m3=sim.material, n=n)
    fused, public = (SE3Controller(params, sim.config.flight, on_invalid="flag", dt=sim.dt) for _ in range(2))
    m = sim.measured
    ms = sim.mission
    rows, out = np.empty((n, sim.pool.data.shape[1])), np.empty((n, OUT_WIDTH))
    ctrl, xfrc = np.zeros(sim.model.nu), np.zeros((sim.model.nbody, 6))
    qpos, qvel = sim.data.qpos.copy(), sim.data.qvel.copy()
    pin_q = sim.index.qpos[pinned].ravel().astype(np.int64)
    pin_val = rng.normal(size=len(pin_q))
    pin_v = sim.index.qvel[pinned].ravel().astype(np.int64)
    empty = np.zeros(0, dtype=np.int64)
    printing, vol = alive.copy(), np.zeros((2, n))
    vol[0] = 0.6 * sim.material  # the first tick of the step used most of what is left
    bad = K.control_tick(sim.pool.data, ms.offset, ms.start_tick, ms.length, sim.tick, res_acc, res_pos, True,
                         m.position, m.velocity, m.rotation, m.angular_velocity, *fused.kernel_arguments(), out,
                         rows, alive, ctrl, sim.index.ctrl.astype(np.int64), True, sim.wind.field(), sim.vel,
                         0.5 * 1.225 * 0.08, pinned, xfrc, sim.index.body.astype(np.int64), qpos, qvel, pin_q,
                         pin_val, pin_v, empty, empty, 0.0, printing, sim.material, vol, 1,
                         sim.dt)
    assert bad == 0
    gathered = sim.pool.gather(ms.rows(sim.tick))
    np.testing.assert_array_equal(rows[:, 21:], gathered[:, 21:])
    thrust, _ = public.compute(FleetState(m.position, m.velocity, m.rotation, m.angular_velocity),
                               R.flat_from_rows(gathered, res_acc, res_pos))
    np.testing.assert_allclose(out[:, O_THRUSTS], thrust, rtol=1e-13, atol=1e-13)
    np.testing.assert_array_equal(ctrl[sim.index.ctrl[0]], out[0, O_THRUSTS])
    assert not ctrl[sim.index.ctrl[1:]].any()
    rel = sim.wind.velocity() - sim.vel
    drag = 0.5 * 1.225 * 0.08 * np.linalg.norm(rel, axis=1, keepdims=True) * rel
    np.testing.assert_allclose(xfrc[sim.index.body[0], :3], drag[0], rtol=1e-13)
    assert not xfrc[sim.index.body[1:]].any()
    flow = np.where(printing, gathered[:, R.FLOW], 0.0) * sim.dt
    np.testing.assert_array_equal(vol[1], np.minimum(flow, np.maximum(sim.material - vol[0], 0.0)))
    np.testing.assert_array_equal(qpos[pin_q], pin_val)
    assert not qvel[pin_v].any()


def test_lookahead_gather_and_step_masks(plan, tmp_path) -> None:
    sim = _sim(plan, tmp_path)
    for _ in range(30):
        sim.step()
    ahead = np.array([1, 5, 40, 10 ** 6])
    want = R.nozzle_from_rows(sim.pool.gather(sim.mission.rows(sim.tick, ahead)))
    np.testing.assert_array_equal(sim.reference_nozzle(ahead), want)
    phase = np.array([0, 4, 7, 4, 2], dtype=np.int64)
    failure = np.array([0, 0, 0, 3, 0], dtype=np.int64)
    masks = np.empty((4, 5), dtype=bool)
    flags = K.step_masks(phase, failure, int(Phase.DOCKED), int(Phase.FINISHED), int(Phase.PRINT), masks)
    alive, held = failure == 0, (phase == 0) | (phase == 7)
    np.testing.assert_array_equal(masks, [alive, held, held | ~alive, (phase == 4) & alive])
    assert flags == 3
