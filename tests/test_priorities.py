"""The SCHED_FIFO priorities of the loops on the camera-to-joints path, against each other.

Each service keeps its own (``REALTIME_PRIORITY`` in its module); the order between them is
what the real-time design rests on, so it is checked here, where every service is installed."""

from __future__ import annotations

from hyperpalm_camera.service import REALTIME_PRIORITY as CAMERA
from hyperpalm_gait.service import REALTIME_PRIORITY as GAIT
from hyperpalm_gesture.service import AFTER_LANDMARKS_PRIORITY, IO_PRIORITY
from hyperpalm_gesture.settings import GestureSettings
from hyperpalm_modes.service import REALTIME_PRIORITY as MODES
from hyperpalm_pose.service import REALTIME_PRIORITY as POSE
from hyperpalm_servo_bridge.service import REALTIME_PRIORITY as BRIDGE


def test_mediapipe_runs_below_every_loop_and_the_gait_above_all() -> None:
    landmarker = GestureSettings().realtime_priority
    assert landmarker < CAMERA < POSE < MODES < BRIDGE < GAIT
    limit = GestureSettings.model_fields["realtime_priority"].metadata
    assert any(getattr(m, "le", None) is not None and m.le < CAMERA for m in limit)


def test_the_gestures_work_after_the_landmarker_outranks_pose_and_modes() -> None:
    # Else the pose service, woken by the landmarks, preempts the MLP on the landmarker's CPU
    # and the gesture reaches modes after the pose; and Zenoh's threads above both, so the
    # landmarks leave as they are put.
    assert max(POSE, MODES) < AFTER_LANDMARKS_PRIORITY < IO_PRIORITY < GAIT
