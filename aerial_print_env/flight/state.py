"""The arrays the controller reads: the fleet's measured state and its flat-output reference.

Both are vectorised over N UAVs (leading axis). World frame z up; body frame x forward, z up;
``rotation`` maps body to world; ``angular_velocity`` is in the body frame (MuJoCo's free-joint
``qvel[3:6]`` convention).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class FleetState:
    """Measured state: ``position``, ``velocity`` (N, 3) world, ``rotation`` (N, 3, 3) body->world,
    ``angular_velocity`` (N, 3) body frame."""

    position: np.ndarray
    velocity: np.ndarray
    rotation: np.ndarray
    angular_velocity: np.ndarray

    @property
    def n(self) -> int:
        return len(self.position)

    @classmethod
    def at_rest(cls, position: np.ndarray) -> "FleetState":
        """Level and still at ``position`` (N, 3)."""
        p = np.atleast_2d(np.asarray(position, float))
        n = len(p)
        return cls(p.copy(), np.zeros((n, 3)), np.tile(np.eye(3), (n, 1, 1)), np.zeros((n, 3)))


@dataclass(frozen=True, eq=False)
class FlatReference:
    """Reference of the flat outputs (body origin position and yaw) and their derivatives:
    ``position``, ``velocity``, ``acceleration``, ``jerk``, ``snap`` (N, 3) world, ``yaw``,
    ``yaw_rate``, ``yaw_acceleration`` (N,). ``omega_d``/``domega_d`` (N, 3), optional: the
    flatness feed-forward angular velocity and acceleration (body frame of R_d) precomputed with
    :func:`aerial_print_env.flight.controller.flat_feedforward`; computed per call when None."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    snap: np.ndarray
    yaw: np.ndarray
    yaw_rate: np.ndarray
    yaw_acceleration: np.ndarray
    omega_d: np.ndarray | None = None
    domega_d: np.ndarray | None = None

    @property
    def n(self) -> int:
        return len(self.position)

    @classmethod
    def hover(cls, position: np.ndarray, yaw: np.ndarray | float = 0.0) -> "FlatReference":
        """Hold ``position`` (N, 3) at ``yaw``."""
        p = np.atleast_2d(np.asarray(position, float))
        n = len(p)
        z = np.zeros((n, 3))
        zy = np.zeros(n)
        return cls(p.copy(), z, z.copy(), z.copy(), z.copy(),
                   np.broadcast_to(np.asarray(yaw, float), (n,)).copy(), zy, zy.copy())
