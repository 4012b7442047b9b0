"""The no-depth driving mode: webcam poses drive with their own gains; poses that restarted
their continuity, or changed between depth and no depth, never drive against the latch."""

import pytest

from hyperpalm_modes.nodepth import nodepth_settings
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_modes.testing import Rig
from hyperpalm_schemas import GestureLabel as L
from hyperpalm_schemas import ModePhase


def push(rig: Rig, dz: float, frames: int = 60, **kw: object) -> float:
    """Hold Open with the hand ``dz`` towards the camera; the last command's vx."""
    rig.hold(L.OPEN, frames, pos=(0.0, 0.0, 0.5 - dz), **kw)
    return rig.take()[-1].vx_mps


def test_no_depth_poses_engage_and_drive_with_the_smaller_camera_axis_gain() -> None:
    rig = Rig.make()
    rig.engage(has_depth=False, quality=0.55)
    state = rig.states()[-1]
    assert state.active and state.no_depth
    assert "without depth" in state.reason
    s, nd = rig.settings, nodepth_settings(rig.settings)
    vx = push(rig, 0.08, has_depth=False, quality=0.55)
    assert vx == pytest.approx(nd.vx_gain * (0.08 - nd.vx_dead_m), rel=1e-3)
    assert nd.vx_gain < s.vx_gain and nd.vx_dead_m > s.vx_dead_m and nd.vx_max < s.vx_max
    # Sideways is not along the camera axis: the depth gain there.
    assert nd.vy_gain == s.vy_gain


def test_the_camera_axis_follows_the_axis_settings() -> None:
    s = ModesSettings(robot_x_axis="-x", robot_y_axis="-z", robot_z_axis="-y")
    nd = nodepth_settings(s)
    assert nd.vy_gain < s.vy_gain and nd.vx_gain == s.vx_gain


def test_no_depth_driving_can_be_switched_off_and_says_why() -> None:
    rig = Rig.make(no_depth=False)
    rig.hold(L.ONE, 2)
    rig.hold(L.OPEN, 4, has_depth=False, quality=0.6)
    assert rig.phase is ModePhase.ARMED
    assert "no-depth driving is off" in rig.states()[-1].blocked


def test_a_refused_open_says_the_pose_quality_and_why() -> None:
    rig = Rig.make()
    rig.hold(L.ONE, 2)
    rig.hold(L.OPEN, 4, quality=0.3)
    assert rig.phase is ModePhase.ARMED
    assert "pose quality 0.30 < 0.50" in rig.svc.clutch.log.entries()[-1].reason
    assert "pose quality 0.30 < 0.50" in rig.states()[-1].blocked  # what the console shows


@pytest.mark.parametrize("change", [{"track": 1}, {"has_depth": False}])
def test_a_pose_that_is_not_the_latched_track_never_drives(change: dict[str, object]) -> None:
    rig = Rig.make()
    rig.engage()
    driving = push(rig, 0.1)
    assert driving > 0.15  # forward
    rig.hold(L.OPEN, 40, pos=(0.0, 0.0, 0.3), quality=0.9, **change)
    cmds = rig.take()
    # Slows down and stops: the restarted pose's 20 cm is never taken as the hand's motion.
    assert all(c.vx_mps <= driving + 1e-9 for c in cmds)
    assert cmds[-1].stop and cmds[-1].vx_mps == 0.0
    assert rig.phase is ModePhase.ARMED
    # The stop says why, so a stop in a live run can be traced to the pose's side.
    expect = "the pose restarted" if "track" in change else "the pose lost its depth"
    assert expect in rig.states()[-1].reason
