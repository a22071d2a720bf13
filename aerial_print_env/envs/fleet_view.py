"""The fleet at a glance, for multi-agent work: which agents fly, print, wait, sit docked, are done or failed.

Every agent's ``info["fleet"]`` in :class:`~aerial_print_env.envs.parallel.AerialPrintParallelEnv`
holds the same :class:`FleetView` of the whole fleet (terminated agents included, so a policy or a
logger sees who failed), read from the mission phases (:class:`aerial_print_env.sim.mission.Phase`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sim.mission import Phase

__all__ = ["AIRBORNE", "FleetView", "fleet_view"]

#: the phases in which a UAV is off its pad (its motors carry it)
AIRBORNE = frozenset({Phase.TAKEOFF, Phase.HOLD, Phase.APPROACH, Phase.PRINT, Phase.CLIMB_OUT, Phase.RETURN})


@dataclass(frozen=True)
class FleetView:
    """Agent names by what their UAVs do now (tuples in agent order). ``flying``: off the pad
    (every airborne phase, printing included); ``printing``: laying its chunk (phase PRINT);
    ``holding``: airborne at its safe point, waiting until its chunk may start (HOLD); ``docked``:
    on its pad with chunks still to print (DOCKED); ``done``: printed its chunks and landed
    (FINISHED); ``failed``: crashed or stopped (FAILED)."""

    flying: tuple[str, ...]
    printing: tuple[str, ...]
    holding: tuple[str, ...]
    docked: tuple[str, ...]
    done: tuple[str, ...]
    failed: tuple[str, ...]

    def counts(self) -> dict[str, int]:
        """How many agents are in each group."""
        return {k: len(v) for k, v in self.__dict__.items()}


_AIR = np.array(sorted(int(p) for p in AIRBORNE))


def fleet_view(agents: list[str], phase: np.ndarray, failure: np.ndarray) -> FleetView:
    """The view of ``agents`` (one per UAV, in UAV order) from the mission phases (N,) and the
    failure codes (N,; nonzero: failed, whatever the phase says)."""
    phase = np.asarray(phase)
    failed = (phase == Phase.FAILED) | (np.asarray(failure) != 0)

    def who(mask: np.ndarray) -> tuple[str, ...]:
        return tuple(agents[i] for i in np.flatnonzero(mask))

    live = ~failed
    return FleetView(flying=who(np.isin(phase, _AIR) & live), printing=who((phase == Phase.PRINT) & live),
                     holding=who((phase == Phase.HOLD) & live), docked=who((phase == Phase.DOCKED) & live),
                     done=who((phase == Phase.FINISHED) & live), failed=who(failed))
