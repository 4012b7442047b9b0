"""A single posed hand rendered once: the fixture for tests and quick experiments."""

from __future__ import annotations

import numpy as np

from hyperpalm_hand_model import HandShape, hand_shape
from hyperpalm_pose.geometry import F64
from hyperpalm_pose.sim.render import D435, SensorModel, render_depth

CLEAN = SensorModel(
    depth_noise_k=0.0, depth_corr_k=0.0, hole_rate=0.0, blob_hole_rate=0.0, flying_rate=0.0,
    edge_drop_rate=0.0, quant_m=1e-6,
)  # fmt: skip
"""A perfect depth camera."""


class PosedHand:
    """Depth, pixel landmarks and world landmarks of the hand at (rot, pos) in front of a D435."""

    def __init__(
        self,
        rot: F64,
        pos: F64,
        sensor: SensorModel = CLEAN,
        seed: int = 0,
        shape: HandShape | None = None,
    ) -> None:
        shape = shape or hand_shape()
        self.rot, self.pos = rot, pos
        self.depth = render_depth(shape, rot, pos, D435, sensor, np.random.default_rng(seed))
        self.joints = shape.landmarks @ rot.T + pos
        self.uv = D435.project(self.joints)
        self.world = shape.landmarks @ rot.T
