"""The body predictor: the gait's slews and walk limits run forward, without touching the shadow."""

from __future__ import annotations

import numpy as np
import pytest

from hyperpalm_robot.description import ROBOT
from hyperpalm_robot.gait import GaitParams
from hyperpalm_robot.gait_controller import GaitController
from hyperpalm_robot.prediction import BodyPredictor

STILL = np.zeros(3)
NEUTRAL = np.zeros(6)


def test_a_stop_predicts_a_body_that_stays_put() -> None:
    path = BodyPredictor().predict(STILL, NEUTRAL, 1.0)
    assert np.allclose(path.position, path.position[0])
    assert path.position[0, 2] == ROBOT.stand_height_m
    assert np.allclose(path.rpy, 0.0)


def test_a_walk_ramps_at_the_gaits_acceleration_and_heads_forward() -> None:
    path = BodyPredictor().predict(np.array([0.3, 0.0, 0.0]), NEUTRAL, 1.5, dt=0.01)
    speed = np.diff(path.position[:, 0]) / 0.01
    assert speed[5] < speed[40] < 0.3 + 1e-9  # accelerating at 0.6 m/s², not a jump
    assert speed[-1] > 0.25
    assert abs(path.position[-1, 1]) < 1e-9


def test_a_turn_curves_the_path_left() -> None:
    path = BodyPredictor().predict(np.array([0.2, 0.0, 0.8]), NEUTRAL, 1.5)
    assert path.position[-1, 1] > 0.02
    assert path.rpy[-1, 2] > 0.5


def test_the_pose_follows_the_gaits_slew_and_limits() -> None:
    target = np.array([0.0, 0.0, -0.03, 0.0, 0.6, 0.0])  # pitch beyond the robot's limit
    path = BodyPredictor().predict(STILL, target, 1.0, dt=0.01)
    limit = ROBOT.pose_limits.pitch_rad
    assert path.rpy[-1, 1] == pytest.approx(min(0.6, limit))
    assert path.rpy[10, 1] == pytest.approx(0.1)  # 1 rad/s for 0.1 s
    assert path.position[-1, 2] == pytest.approx(ROBOT.stand_height_m - 0.03)


def test_the_gaits_own_settings_change_the_prediction() -> None:
    slow = GaitController(GaitParams(accel_mps2=0.2))
    fast = BodyPredictor().predict(np.array([0.3, 0.0, 0.0]), NEUTRAL, 1.0)
    sluggish = BodyPredictor(slow).predict(np.array([0.3, 0.0, 0.0]), NEUTRAL, 1.0)
    assert sluggish.position[-1, 0] < 0.6 * fast.position[-1, 0]


def test_predicting_leaves_the_shadow_and_following_moves_it() -> None:
    p = BodyPredictor()
    p.predict(np.array([0.3, 0.0, 0.0]), NEUTRAL, 1.0)
    assert not p.shadow.walking and np.allclose(p.shadow.pose, 0.0)
    p.follow(0.5, np.array([0.3, 0.0, 0.0]), NEUTRAL)
    assert p.shadow.walking
    # From a walk already under way the body covers more ground than from a stand.
    ahead = p.predict(np.array([0.3, 0.0, 0.0]), NEUTRAL, 1.0).position[-1, 0]
    p.reset()
    assert ahead > p.predict(np.array([0.3, 0.0, 0.0]), NEUTRAL, 1.0).position[-1, 0] + 0.03


def test_a_coarse_step_keeps_the_path_of_the_gaits_10_ms_step() -> None:
    v, pose = np.array([0.25, 0.1, 0.6]), np.array([0.0, 0.0, -0.02, 0.2, 0.1, 0.0])
    fine = BodyPredictor().predict(v, pose, 1.5, dt=0.01)
    coarse = BodyPredictor().predict(v, pose, 1.5, dt=0.05)
    assert np.max(np.abs(fine.position[::5] - coarse.position)) < 0.006
    assert np.max(np.abs(fine.rpy[::5] - coarse.rpy)) < np.radians(1.0)


def test_the_ghost_joints_are_the_gaits_ik_at_the_end() -> None:
    path = BodyPredictor().predict(STILL, NEUTRAL, 0.5)
    q = GaitController().step(0.01, STILL, NEUTRAL)
    assert np.allclose(path.joints_end, q, atol=1e-6)


def test_a_retuned_shadow_walks_on_at_the_new_limit() -> None:
    """Live settings: mid-walk, the gait's speed limit drops; the shadow keeps its stride and
    slows at the gait's deceleration, and a prediction from it tops out at the new limit."""
    from hyperpalm_robot.gait_tuning import GaitTuning

    walk = np.array([0.3, 0.0, 0.0])
    p = BodyPredictor()
    p.follow(1.0, walk, NEUTRAL)
    phase = p.shadow.gait.phase
    p.retune(GaitTuning(max_vx_mps=0.1, accel_mps2=0.4))
    assert p.shadow.walking and p.shadow.gait.phase == phase  # no stand-up, no phase jump
    path = p.predict(walk, NEUTRAL, 1.5, dt=0.01)
    speed = np.diff(path.position[:, 0]) / 0.01
    assert speed[0] > 0.25 and speed[-1] == pytest.approx(0.1, abs=1e-6)
    assert speed[20] == pytest.approx(speed[0] - 0.4 * 0.2, abs=0.02)  # slows at 0.4 m/s²
    p.reset()  # the robot stands up again: still under the new settings
    again = p.predict(walk, NEUTRAL, 1.5, dt=0.01)
    assert np.max(np.diff(again.position[:, 0]) / 0.01) == pytest.approx(0.1, abs=1e-6)


def test_tuning_from_the_gaits_settings_ignores_what_it_does_not_know() -> None:
    from hyperpalm_robot.gait_tuning import GaitTuning

    t = GaitTuning.from_values({"max_vx_mps": 0.2, "balance": True, "commander": "x"})
    assert t == GaitTuning(max_vx_mps=0.2)
    assert t.controller().gait.params.max_vx_mps == 0.2
