"""Gymnasium registration of the single-UAV environment and its batched vector entry point, done when

``gym.make("AerialPrint-v0")`` works after ``import aerial_print_env``, and
``gym.make("aerial_print_env:AerialPrint-v0")`` works with no import of ours (Gymnasium imports
the module named before the colon, which registers the id).
"""

from __future__ import annotations

ENV_ID = "AerialPrint-v0"
ENTRY_POINT = "aerial_print_env.envs.single:AerialPrintEnv"
#: ``gym.make_vec(ENV_ID, num_envs=N, vectorization_mode="vector_entry_point")``: the batched env
VECTOR_ENTRY_POINT = "aerial_print_env.envs.vector:AerialPrintVectorEnv"


def register_envs() -> None:
    """Register ``AerialPrint-v0`` with Gymnasium (idempotent)."""
    from gymnasium.envs.registration import register, registry

    if ENV_ID not in registry:
        register(id=ENV_ID, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT,
                 disable_env_checker=False)
