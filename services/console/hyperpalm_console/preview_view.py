"""The command preview drawn in the legs view: the predicted body path and a ghost robot at its
end, in the view's frame (the body now at the origin, x along its heading, level)."""

from __future__ import annotations

from typing import Any

import numpy as np

from hyperpalm_console.legs import leg_chain
from hyperpalm_robot.description import LEGS, ROBOT, RobotDescription
from hyperpalm_schemas import CommandPreview
from hyperpalm_schemas.rotations import rpy_to_matrix


def _box(robot: RobotDescription) -> np.ndarray:
    half = np.asarray(robot.body_size_m, dtype=float) / 2
    signs = [(sx, sy, sz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    return np.array(signs, dtype=float) * half


def preview_view(msg: CommandPreview, robot: RobotDescription = ROBOT) -> dict[str, Any]:
    """JSON-ready drawing data: the path's points, the ghost's leg chains and body corners
    (the corners in the legs view's order), all relative to the body now."""
    path = np.asarray(msg.positions_m, dtype=float)
    rpy = np.asarray(msg.rpy_rad, dtype=float)
    start = path[0]
    rel = path - start
    end_rot = rpy_to_matrix(*rpy[-1])
    start_rot = rpy_to_matrix(*rpy[0])
    # The ghost is the body at the end, moved as the body moves from now to then.
    move = end_rot @ start_rot.T
    q = np.asarray(msg.joints_end_rad, dtype=float)
    chains = {
        leg: np.round(leg_chain(q[3 * i : 3 * i + 3], leg, robot) @ move.T + rel[-1], 4).tolist()
        for i, leg in enumerate(LEGS)
    }
    return {
        "path": np.round(rel, 4).tolist(),
        "ghost_chains": chains,
        "ghost_box": np.round(_box(robot) @ move.T + rel[-1], 4).tolist(),
        "holding": msg.holding,
        "preview": msg.preview,
        "engagement": msg.engagement,
        "still_s": msg.still_s,
        "confirm_still_s": msg.confirm_still_s,
        "horizon_s": round(msg.dt_s * (len(path) - 1), 3),
        "command": {
            "vx_mps": msg.vx_mps,
            "vy_mps": msg.vy_mps,
            "yaw_rate_rps": msg.yaw_rate_rps,
            "pose": list(msg.pose),
        },
    }
