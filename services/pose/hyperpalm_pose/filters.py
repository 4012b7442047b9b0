"""One Euro filter (Casiez et al. 2012) for positions and rotations."""

from __future__ import annotations

import numpy as np

from hyperpalm_pose.geometry import F64, vector_norm
from hyperpalm_schemas.rotations import matrix_to_quat, quat_to_matrix


def _alpha(cutoff_hz: float, dt: float) -> float:
    tau = 1.0 / (2 * np.pi * cutoff_hz)
    return 1.0 / (1.0 + tau / dt)


class OneEuro:
    """Low-pass whose cutoff rises with speed: still hands stay still, moving hands lag little."""

    def __init__(
        self, min_cutoff_hz: float = 1.0, beta: float = 0.5, d_cutoff_hz: float = 1.0
    ) -> None:
        self.min_cutoff = min_cutoff_hz
        self.beta = beta
        self.d_cutoff = d_cutoff_hz
        self.x: F64 | None = None
        self.dx: F64 | None = None
        self.t: float | None = None

    def reset(self) -> None:
        self.x = self.dx = self.t = None

    def __call__(self, x: F64, t_s: float, min_cutoff_hz: float | None = None) -> F64:
        """The filtered value; ``min_cutoff_hz`` overrides the still-hand cut-off for this
        sample (lower for a noisier measurement)."""
        if self.x is None or self.dx is None or self.t is None or t_s <= self.t:
            self.x, self.dx, self.t = x.copy(), np.zeros_like(x), t_s
            return x
        dt = t_s - self.t
        dx = (x - self.x) / dt
        self.dx = self.dx + _alpha(self.d_cutoff, dt) * (dx - self.dx)
        base = self.min_cutoff if min_cutoff_hz is None else min_cutoff_hz
        cutoff = base + self.beta * vector_norm(self.dx)
        self.x = self.x + _alpha(cutoff, dt) * (x - self.x)
        self.t = t_s
        return self.x


class PoseFilter:
    """One Euro on position (m) and on the quaternion (kept in one hemisphere)."""

    def __init__(self, min_cutoff_hz: float, beta_pos: float, beta_rot: float) -> None:
        self.pos = OneEuro(min_cutoff_hz, beta_pos)
        self.rot = OneEuro(min_cutoff_hz, beta_rot)

    def reset(self) -> None:
        self.pos.reset()
        self.rot.reset()

    def __call__(
        self, position: F64, rotation: F64, t_s: float, rot_cutoff_hz: float | None = None
    ) -> tuple[F64, F64]:
        q = matrix_to_quat(rotation)
        if self.rot.x is not None and np.dot(q, self.rot.x) < 0:
            q = -q
        qf = self.rot(q, t_s, rot_cutoff_hz)
        return self.pos(position, t_s), quat_to_matrix(qf / vector_norm(qf))
