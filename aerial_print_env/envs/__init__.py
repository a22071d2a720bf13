"""envs stage: the PettingZoo fleet environment and the Gymnasium single-UAV environment.

Importing this package registers ``AerialPrint-v0``; the environment classes are imported lazily.
"""

from __future__ import annotations

from typing import Any

from .registration import ENV_ID, register_envs

register_envs()


def parallel_env(**kwargs: Any):  # noqa: ANN201  (lazy: importing the package stays cheap)
    """The PettingZoo fleet environment (:class:`aerial_print_env.envs.parallel.AerialPrintParallelEnv`)."""
    from .parallel import parallel_env as make

    return make(**kwargs)


__all__ = ["ENV_ID", "parallel_env", "register_envs"]
