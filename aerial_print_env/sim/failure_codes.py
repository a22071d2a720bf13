"""The failure codes of the fleet simulator: one named layout, read by the compiled failure checks
(:func:`aerial_print_env.sim.failures.failure_kernel`), the simulator, the environments and the tests."""

from __future__ import annotations

import enum


class Failure(enum.IntEnum):
    """Why a UAV was terminated (0: it was not)."""

    NONE = 0
    HIT_GROUND = 1
    HIT_UAV = 2
    HIT_PART = 3
    FLIP = 4
    LEFT_SITE = 5
    NAN_STATE = 6

    @property
    def reason(self) -> str:
        return self.name.lower()
