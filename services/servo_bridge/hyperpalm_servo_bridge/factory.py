"""Building the bridge's parts from settings: the safety configuration and the driver."""

from __future__ import annotations

from hyperpalm_servo_bridge.calibration import load_calibration
from hyperpalm_servo_bridge.drivers.base import ServoDriver, create
from hyperpalm_servo_bridge.limits import RobotLimits, sit_pose, stand_pose
from hyperpalm_servo_bridge.safety import SafetyConfig
from hyperpalm_servo_bridge.settings import ServoBridgeSettings

_HARDWARE = ("pca9685", "feetech", "dynamixel")


def safety_config(s: ServoBridgeSettings, limits: RobotLimits) -> SafetyConfig:
    return SafetyConfig(
        lower=limits.lower,
        upper=limits.upper,
        sit_pose=sit_pose(s.sit_hip_height_m),
        hold_pose=stand_pose() if s.watchdog_hold_pose == "stand" else None,
        hold_settle_rps=s.watchdog_hold_settle_rps,
        max_speed_rps=min(s.max_speed_rps, limits.max_speed_rps),
        hold_after_s=s.watchdog_hold_ms / 1e3,
        sit_after_s=s.watchdog_sit_ms / 1e3,
        sit_speed_rps=s.sit_speed_rps,
        sit_settle_s=s.sit_settle_ms / 1e3,
        ramp_s=s.startup_ramp_s,
        lease_s=s.lease_ms / 1e3,
        max_age_s=s.max_target_age_ms / 1e3,
        max_driver_faults=s.max_bus_faults,
        refuse_synthetic=s.driver in _HARDWARE and not s.allow_synthetic_input,
    )


def build_driver(s: ServoBridgeSettings) -> ServoDriver:
    """The driver named in settings; hardware drivers need a calibration file."""
    if s.driver == "dry-run":
        return create("dry-run", initial_rad=sit_pose(s.sit_hip_height_m))
    if s.driver not in _HARDWARE:
        return create(s.driver)
    if s.calibration_file is None:
        raise ValueError(f"driver {s.driver!r} needs HYPERPALM_SERVO_BRIDGE_CALIBRATION_FILE")
    cal = load_calibration(s.calibration_file)
    timeout = s.bus_timeout_ms / 1e3
    if s.driver == "pca9685":
        return create(
            "pca9685",
            calibration=cal,
            i2c_bus=s.i2c_bus,
            address=s.i2c_address,
            frequency_hz=s.pwm_hz,
        )
    if s.driver == "feetech":
        return create(
            "feetech",
            calibration=cal,
            port=s.port,
            baudrate=s.baudrate,
            series=s.feetech_series,
            timeout_s=timeout,
        )
    return create("dynamixel", calibration=cal, port=s.port, baudrate=s.baudrate, timeout_s=timeout)
