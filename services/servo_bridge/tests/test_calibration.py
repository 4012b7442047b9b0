"""Calibration files, the unit conversions, and the calibration command (on the dry-run driver)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from hyperpalm_schemas import JOINT_NAMES
from hyperpalm_servo_bridge import calibration_tool as calibrate
from hyperpalm_servo_bridge.calibration import (
    RobotCalibration,
    default_calibration,
    load_calibration,
    save_calibration,
)
from hyperpalm_servo_bridge.drivers.dry_run import DryRunDriver
from hyperpalm_servo_bridge.limits import robot_limits, sit_pose, stand_pose


def skewed(driver: str) -> RobotCalibration:
    cal = default_calibration(driver)
    joints = tuple(
        j.model_copy(update={"offset_rad": 0.05 * (i - 6), "direction": -1 if i % 2 else 1})
        for i, j in enumerate(cal.joints)
    )
    return RobotCalibration(robot="hp1", kind=cal.kind, joints=joints)


@pytest.mark.parametrize("suffix", [".toml", ".json"])
@pytest.mark.parametrize("driver", ["pca9685", "feetech"])
def test_file_round_trip(tmp_path: Path, suffix: str, driver: str) -> None:
    cal = skewed(driver)
    path = tmp_path / f"cal{suffix}"
    save_calibration(cal, path)
    assert load_calibration(path) == cal


def test_units_round_trip_and_direction() -> None:
    cal = skewed("feetech")
    q = stand_pose()
    np.testing.assert_allclose(cal.to_joint(cal.to_units(q)), q, atol=1e-12)
    units = cal.to_units(np.zeros(12))
    # joint 0: +1 direction, offset -0.3 rad -> below centre by 0.3 rad worth of ticks
    assert units[0] == pytest.approx(2048 - 0.3 * 4096 / (2 * math.pi))
    one = np.zeros(12)
    one[1] = 0.1
    assert cal.to_units(one)[1] < cal.to_units(np.zeros(12))[1]  # direction -1


def test_conversion_refuses_nan_and_clamps_to_the_servo_range() -> None:
    cal = default_calibration("pca9685")
    with pytest.raises(ValueError):
        cal.to_units(np.full(12, np.nan))
    assert np.all(cal.to_units(np.full(12, 100.0)) == 2500.0)


def test_wrong_joint_set_and_pwm_channel_are_refused() -> None:
    data = default_calibration("feetech").model_dump()
    data["joints"] = data["joints"][::-1]
    with pytest.raises(ValidationError, match="in order"):
        RobotCalibration.model_validate(data)
    data = default_calibration("pca9685").model_dump()
    data["joints"][11]["servo_id"] = 16
    with pytest.raises(ValidationError, match="0-15"):
        RobotCalibration.model_validate(data)


def test_duplicate_ids_and_bad_ranges_are_refused() -> None:
    data = default_calibration("feetech").model_dump()
    data["joints"][3]["servo_id"] = data["joints"][4]["servo_id"]
    with pytest.raises(ValidationError, match="unique"):
        RobotCalibration.model_validate(data)
    data = default_calibration("feetech").model_dump()
    data["joints"][0]["center"] = 5000.0
    with pytest.raises(ValidationError):
        RobotCalibration.model_validate(data)
    data = default_calibration("feetech").model_dump()
    data["joints"][0]["direction"] = 0
    with pytest.raises(ValidationError):
        RobotCalibration.model_validate(data)


def test_zero_offsets_makes_the_held_pose_read_true() -> None:
    truth = skewed("feetech")
    stand = stand_pose()
    raw = truth.to_units(stand)  # what the encoders show with the robot held standing
    guess = default_calibration("feetech")
    fixed = calibrate.zero_offsets(guess, guess.to_joint(raw), stand)
    np.testing.assert_allclose(fixed.to_joint(raw), stand, atol=1e-9)


def test_move_joint_is_slow_single_joint_and_within_limits() -> None:
    driver = DryRunDriver(initial_rad=sit_pose())
    limits = robot_limits()
    start = sit_pose()
    q = calibrate.move_joint(
        driver, limits, start, 0, target=5.0, speed_rps=9.0, rate_hz=50, sleep=lambda _s: None
    )
    assert q[0] == pytest.approx(limits.upper[0])
    np.testing.assert_allclose(q[1:], start[1:])
    steps = np.diff(np.array([h[1][0] for h in driver.history]))
    assert np.max(np.abs(steps)) <= calibrate.MAX_SPEED_RPS / 50 + 1e-12
    assert all(np.allclose(h[1][1:], start[1:]) for h in driver.history)


def test_cli_init_and_dry_run_move(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "robot.toml"
    assert calibrate.main(["init", "--driver", "feetech", "--out", str(out)]) == 0
    assert load_calibration(out) == default_calibration("feetech")
    code = calibrate.main(
        ["move", "--driver", "dry-run", "--joint", "fl_hip", "--to", "0.02", "--speed", "1.0"]
    )
    assert code == 0
    assert "fl_hip: commanded +0.0200 rad, measured +0.0200 rad" in capsys.readouterr().out
    assert JOINT_NAMES[0] == "fl_hip"
