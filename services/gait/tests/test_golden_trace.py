"""The gait controller's joint targets over a scripted session (stand-up, walks, turns, a
raised and tilted body, balance feedback, bad input) equal the trace recorded before its
hot paths were rewritten, to 1e-9 rad.

Rewrite the trace (only on purpose, from the code whose outputs are the reference):
    python services/gait/tests/test_golden_trace.py --write
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from hyperpalm_robot.balance import Balance, Measured
from hyperpalm_robot.gait_controller import GaitController
from hyperpalm_robot.kinematics import standing_angles

TRACE = Path(__file__).with_name("data") / "gait_golden_trace.npz"
DT = 0.01
STEPS = 900


def command(i: int) -> tuple[np.ndarray, np.ndarray]:
    """Velocity (vx, vy, yaw rate) and pose (x, y, z, roll, pitch, yaw) at step ``i``."""
    t = i * DT
    v = np.zeros(3)
    pose = np.zeros(6)
    if 1.0 <= t < 3.0:  # walk forward, the body raised: the walk-reach bisection acts
        v[:] = 0.2, 0.0, 0.0
        pose[2], pose[4] = 0.02, 0.1
    elif 3.0 <= t < 5.0:  # curve and sidestep, body shifted and rolled
        v[:] = 0.15, 0.08, 0.6 * math.sin(t)
        pose[:] = 0.01, -0.01, 0.0, 0.12, -0.05, 0.1
    elif 5.0 <= t < 6.0:  # beyond the envelope, and a NaN now and then
        v[:] = 0.5, -0.3, 1.5
        if i % 17 == 0:
            v[1] = math.nan
            pose[3] = math.inf
    elif 6.0 <= t < 7.5:  # stop, crouched and tilted
        pose[:] = 0.0, 0.0, -0.04, -0.2, 0.15, -0.2
    elif t >= 7.5:  # walk backwards
        v[:] = -0.15, 0.0, -0.3
    return v, pose


def measured(i: int) -> Measured | None:
    """Balance feedback on most steps; none now and then (stale body state)."""
    if i % 13 == 5:
        return None
    t = i * DT
    tilt = np.array([0.03 * math.sin(3 * t), 0.02 * math.cos(2 * t)])
    velocity = None if i % 29 == 0 else np.array([0.1 * math.sin(t), 0.02])
    return Measured(tilt, velocity, i)


def run() -> np.ndarray:
    """Joint targets (STEPS, 12) and the controller's counters in the last row's place."""
    controller = GaitController(balance=Balance())
    sitting = standing_angles() + np.tile([0.0, 0.6, -0.9], 4)
    controller.begin_stand(sitting, 0.8)
    rows = []
    for i in range(STEPS):
        v, pose = command(i)
        q = controller.step(DT, v, pose, measured(i), legs_follow=i % 50 != 7)
        rows.append(q)
    c = controller
    counters = [c.unreachable, c.speed_limited, c.lowered, c.balanced, c.slowed]
    rows.append(np.array(counters + [0] * 7, dtype=float))
    return np.array(rows)


def test_joint_targets_match_the_recorded_trace() -> None:
    expected = np.load(TRACE)["q"]
    got = run()
    np.testing.assert_array_equal(got[-1], expected[-1])  # the counters, exactly
    np.testing.assert_allclose(got[:-1], expected[:-1], atol=1e-9, rtol=0)
    assert expected[-1][2] > 50 and expected[-1][3] > 500  # the session reached those paths


if __name__ == "__main__" and "--write" in sys.argv:
    TRACE.parent.mkdir(exist_ok=True)
    np.savez_compressed(TRACE, q=run())
    print(f"wrote {TRACE}")
