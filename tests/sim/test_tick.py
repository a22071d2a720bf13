"""The compiled control tick against the public controller path and plain numpy."""

from __future__ import annotations

import numpy as np

from aerial_print_env.envs.assets import build_assets
from aerial_print_env.flight.controller import SE3Controller
from aerial_print_env.flight.kernel import O_THRUSTS, OUT_WIDTH
from aerial_print_env.flight.params import VehicleParams
from aerial_print_env.flight.state import FleetState
from aerial_print_env.sim import tick as K
from aerial_print_env.sim import references as R
from aerial_print_env.sim.mission import Phase
from aerial_print_env.sim.world import FleetSim

from .conftest import small_config


def test_pool_columns_match_the_track_layout() -> None:
    names = list(R.COLUMNS)
    assert names.index("position") == 0 and names.index("velocity") == 1 and names.index("acceleration") == 2
    assert 3 * names.index("omega_d") == 15 and 3 * names.index("domega_d") == 18
    assert K._YAW == R.REF_YAW and K._FLOW == R.FLOW


def track_rows(mission, tick: int, ahead: np.ndarray) -> np.ndarray:
    """Pool rows (N, L) of every UAV's reference ``ahead`` ticks after ``tick``, clamped to its track."""
    k = tick - mission.start_tick[:, None] + np.asarray(ahead)[None, :]
    return mission.offset[:, None] + np.minimum(np.maximum(k, 0), (mission.length - 1)[:, None])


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
    masks = np.zeros((K.MASKS, n), dtype=bool)
    masks[K.MASK_ALIVE], masks[K.MASK_PINNED], masks[K.MASK_PRINTING] = alive, pinned, printing
    actuators = np.empty((n, K.ACT_WIDTH), dtype=np.int64)
    actuators[:, K.ACT_BODY], actuators[:, K.ACT_ROTOR:K.ACT_ROTOR + 4] = sim.index.body, sim.index.ctrl
    actuators[:, K.ACT_ARM] = -1  # no arm servo follows the tool axis here
    scalars = np.empty(K.SC_WIDTH)
    scalars[K.SC_TILT], scalars[K.SC_DT], scalars[K.SC_K_DRAG] = 0.0, sim.dt, 0.5 * 1.225 * 0.08
    bad = K.control_tick(sim.pool.data, ms.track, sim.tick, np.hstack([res_acc, res_pos]),
                         (m.position, m.velocity, m.rotation, m.angular_velocity), fused.kernel_arguments(), out,
                         rows, masks, actuators, (ctrl, xfrc, qpos, qvel), (pin_q, pin_v, empty, empty), pin_val,
                         sim.wind.field(), sim.vel, sim.material, vol, scalars, 1)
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
    want = R.nozzle_from_rows(sim.pool.gather(track_rows(sim.mission, sim.tick, ahead)))
    np.testing.assert_array_equal(sim.reference_nozzle(ahead), want)
    phase = np.array([0, 4, 7, 4, 2], dtype=np.int64)
    failure = np.array([0, 0, 0, 3, 0], dtype=np.int64)
    masks = np.empty((K.MASKS, 5), dtype=bool)
    flags = K.step_masks(phase, failure, int(Phase.DOCKED), int(Phase.FINISHED), int(Phase.PRINT), masks)
    alive, held = failure == 0, (phase == 0) | (phase == 7)
    np.testing.assert_array_equal(masks, [alive, held, held | ~alive, (phase == 4) & alive])
    assert flags == 3
