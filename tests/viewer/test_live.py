"""``render_mode="human"``: both environments show the live view (a viser server) while they run."""

from __future__ import annotations

import numpy as np

from aerial_print_env.envs.parallel import AerialPrintParallelEnv
from aerial_print_env.envs.small_world import small_world_kwargs


def test_parallel_env_human_render(tmp_path) -> None:
    env = AerialPrintParallelEnv(render_mode="human", **small_world_kwargs(
        env={"cache_dir": str(tmp_path), "viewer_port": 0}))
    env.reset(seed=0)
    for _ in range(3):
        env.step({})
    live = env._viewer
    assert live is not None and live.fleet.n == env.sim.n
    live.update(force=True)
    assert np.allclose(live.fleet.frames[0].position, env.sim.pos[0], atol=1e-6)
    assert env.render() is None
    env.close()
    assert env._viewer is None


def test_single_env_human_render(tmp_path) -> None:
    from aerial_print_env.envs.single import AerialPrintEnv

    env = AerialPrintEnv(render_mode="human", **small_world_kwargs(env={"cache_dir": str(tmp_path),
                                                                        "viewer_port": 0}))
    env.reset(seed=0, options={"chunk": 0})
    env.step(np.zeros(6, np.float32))
    assert env._viewer is not None and env._viewer.sim is env.sim
    env.reset(seed=0, options={"chunk": 1})
    env.step(np.zeros(6, np.float32))
    assert env._viewer.sim is env.sim
    env.close()
