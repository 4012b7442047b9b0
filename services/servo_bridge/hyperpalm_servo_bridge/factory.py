"""Building the bridge's parts from settings: the safety configuration and the driver."""

from __future__ import annotations

from pydantic import ValidationError

from hyperpalm_runtime.config_errors import ConfigError, did_you_mean
from hyperpalm_servo_bridge.calibration import RobotCalibration, load_calibration
from hyperpalm_servo_bridge.drivers.base import ServoDriver, create, names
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


def calibration(s: ServoBridgeSettings) -> RobotCalibration:
    """The calibration file a hardware driver needs, read and validated; ConfigError (one line
    naming the setting) if it is not given, missing or invalid."""
    name = "HYPERPALM_SERVO_BRIDGE_CALIBRATION_FILE"
    if s.calibration_file is None:
        raise ConfigError(f"HYPERPALM_SERVO_BRIDGE_DRIVER={s.driver} needs {name}")
    if not s.calibration_file.is_file():
        raise ConfigError(f"{name}={s.calibration_file}: no such file")
    try:
        return load_calibration(s.calibration_file)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        msg = str(first["msg"]).removeprefix("Value error, ")
        detail = f"{where}: {msg}" if where else msg
        raise ConfigError(f"{name}={s.calibration_file}: {detail}") from None
    except ValueError as exc:  # not TOML / JSON
        raise ConfigError(f"{name}={s.calibration_file}: unreadable ({exc})") from None


def build_driver(s: ServoBridgeSettings) -> ServoDriver:
    """The driver named in settings; hardware drivers need a calibration file."""
    if s.driver not in names():
        raise ConfigError(
            f"HYPERPALM_SERVO_BRIDGE_DRIVER={s.driver}: no such driver"
            f"{did_you_mean(s.driver, names())} (known: {', '.join(names())})"
        )
    if s.driver == "dry-run":
        return create("dry-run", initial_rad=sit_pose(s.sit_hip_height_m))
    if s.driver not in _HARDWARE:
        return create(s.driver)
    cal = calibration(s)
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
