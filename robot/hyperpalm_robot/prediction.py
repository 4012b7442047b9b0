"""Where a body command takes the body over the next second or two: the gait's own pose slews,
walk limits and trot run forward on a copy of its state (no IK but at the end, no physics).

The body frame's origin walks at the trot's smoothed velocity; the body pose is its offset from
there. Paths are in the frame of the body's heading and stance origin at the start (x forward,
y left, z up), so a viewer places them at the measured body.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from hyperpalm_robot.description import ROBOT, RobotDescription
from hyperpalm_robot.gait_controller import GaitController
from hyperpalm_robot.gait_tuning import GaitTuning
from hyperpalm_robot.kinematics import body_ik_rolling
from hyperpalm_schemas.rotations import planar_rotation


@dataclass(frozen=True)
class BodyPath:
    """The predicted body: times (N,), positions (N, 3) and roll, pitch, yaw (N, 3), then the
    joint angles (12,) at the end, for a ghost robot."""

    t: np.ndarray
    position: np.ndarray
    rpy: np.ndarray
    joints_end: np.ndarray


class BodyPredictor:
    """A shadow of the gait's controller, stepped with the commands sent, that predicts ahead.

    ``follow`` keeps it in step with the robot (the commands that went out, at their spacing);
    ``predict`` runs a copy forward under one command and leaves the shadow as it was.
    """

    def __init__(
        self, controller: GaitController | None = None, robot: RobotDescription = ROBOT
    ) -> None:
        """``controller``: one built as the gait builds its own (``GaitTuning.controller``
        with the gait's settings); the defaults are the gait's defaults. Its balance feedback
        is dropped: a prediction has no measured body to close the loop on."""
        self.robot = robot
        self._fresh = controller or GaitController(robot=robot)
        self._fresh.balance = None
        self.shadow = copy.deepcopy(self._fresh)

    def snapshot(self) -> GaitController:
        """A copy of the shadow to run forward (the robot description and trot parameters,
        immutable, are shared: copying them was two thirds of the cost)."""
        c = self.shadow
        return copy.deepcopy(c, {id(c.robot): c.robot, id(c.gait.params): c.gait.params})

    def retune(self, tuning: GaitTuning) -> None:
        """The gait took new settings while running (live parameters): the shadow goes on from
        where it is under them, as the gait's own controller does, and so does a later reset."""
        tuning.apply(self._fresh)
        tuning.apply(self.shadow)

    def reset(self) -> None:
        """The robot stands again from neutral (started, or ready after an interruption)."""
        self.shadow = copy.deepcopy(self._fresh)

    def follow(self, dt: float, velocity: np.ndarray, pose: np.ndarray) -> None:
        """The gait obeyed ``velocity`` (vx, vy, yaw rate) and ``pose`` (6,) for ``dt`` s."""
        while dt > 1e-9:  # the gait's own 10 ms steps or fewer: its slews are per step
            h = min(dt, 0.05)
            self.shadow.advance(h, velocity, pose)
            dt -= h

    def predict(
        self, velocity: np.ndarray, pose: np.ndarray, horizon_s: float = 1.5, dt: float = 0.05
    ) -> BodyPath:
        """``predict_from`` a copy of the shadow: the shadow stays as it was."""
        return predict_from(self.snapshot(), velocity, pose, horizon_s, dt, self.robot)


def predict_from(
    c: GaitController,
    velocity: np.ndarray,
    pose: np.ndarray,
    horizon_s: float = 1.5,
    dt: float = 0.05,
    robot: RobotDescription = ROBOT,
) -> BodyPath:
    """The body under (``velocity``, ``pose``) held for ``horizon_s`` from the state of ``c``
    (which it advances), sampled every ``dt`` (the first sample is now). Rows of (n, 3) and
    (n, 6) arrays are the commands of the n steps in turn (the last one held), for a command
    that is itself still slewing. The slews are linear approaches, so a coarser step than the
    gait's 10 ms changes the path by little (tested against 10 ms and the sim)."""
    n = max(1, round(horizon_s / dt))
    v_rows, p_rows = np.atleast_2d(velocity), np.atleast_2d(pose)
    t = np.arange(n + 1) * dt
    position, rpy = np.zeros((n + 1, 3)), np.zeros((n + 1, 3))
    origin, heading = np.zeros(2), 0.0
    feet, body_rpy = c.gait.feet.copy(), c.pose[3:].copy()
    for k in range(n + 1):
        offset = planar_rotation(heading) @ c.pose[:2]
        position[k] = (*(origin + offset), robot.stand_height_m + c.pose[2])
        rpy[k] = (c.pose[3], c.pose[4], heading + c.pose[5])
        if k == n:
            break
        row_v, row_p = v_rows[min(k, len(v_rows) - 1)], p_rows[min(k, len(p_rows) - 1)]
        feet, body_rpy = c.advance(dt, row_v, row_p)
        vx, vy, wz = c.gait.velocity
        # The walked velocity holds over the step (the trot's own slide of the feet).
        origin = origin + planar_rotation(heading + 0.5 * wz * dt) @ np.array([vx, vy]) * dt
        heading += wz * dt
    joints, _ = body_ik_rolling(feet, c.pose[:3], body_rpy, robot)
    return BodyPath(t, position, rpy, np.asarray(joints, dtype=float))
