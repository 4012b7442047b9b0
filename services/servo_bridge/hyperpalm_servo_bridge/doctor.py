"""``hyperpalm doctor``'s check of the servo calibration file (entry point ``hyperpalm.doctor``)
against the robot description: the right kind for the driver,
this robot's id, the poses the bridge commands inside each servo's range (else FAIL), and each
joint's whole range of motion too (else warn: the servo's end clamps it)."""

from __future__ import annotations

from pathlib import Path

Row = tuple[str, str, str]
"""(status: ok / warn / FAIL, check, detail)."""


def ok(check: str, detail: str) -> Row:
    return ("ok", check, detail)


def warn(check: str, detail: str) -> Row:
    return ("warn", check, detail)


def fail(check: str, detail: str) -> Row:
    return ("FAIL", check, detail)


KIND_OF_DRIVER = {"pca9685": "pwm", "feetech": "ticks", "dynamixel": "ticks"}


def check(robot: str = "hp1", calibration: Path | None = None) -> list[Row]:
    """``path`` (or the servo bridge's configured file) checked as the bridge would load it."""
    path = calibration
    from hyperpalm_runtime.config_errors import ConfigError
    from hyperpalm_schemas import JOINT_NAMES
    from hyperpalm_servo_bridge.calibration import JointCalibration
    from hyperpalm_servo_bridge.factory import calibration as checked_calibration
    from hyperpalm_servo_bridge.limits import robot_limits, sit_pose, stand_pose
    from hyperpalm_servo_bridge.settings import ServoBridgeSettings

    try:
        settings = ServoBridgeSettings()
    except ValueError:
        return [warn("calibration", "not checked: the servo bridge's settings are invalid")]
    if path is not None:
        settings = settings.model_copy(update={"calibration_file": path})
    driver = settings.driver
    if driver not in KIND_OF_DRIVER and settings.calibration_file is None:
        return [ok("calibration", f"driver {driver}: no calibration needed")]
    try:
        cal = checked_calibration(settings)
    except ConfigError as exc:
        return [fail("calibration", f"{exc}: write one with the calibration tool")]
    where = settings.calibration_file
    found: list[Row] = []
    want = KIND_OF_DRIVER.get(driver)
    if want is not None and cal.kind != want:
        found.append(
            fail("calibration", f"{where}: kind {cal.kind!r}, driver {driver} needs {want!r}")
        )
    if cal.robot != robot:
        found.append(warn("calibration", f"{where} is for robot {cal.robot!r}, this is {robot!r}"))
    limits = robot_limits()
    unit = "µs" if cal.kind == "pwm" else "ticks"
    poses = {"sit": sit_pose(settings.sit_hip_height_m), "stand": stand_pose()}
    outside: dict[str, list[str]] = {pose: [] for pose in poses}
    clamped: list[str] = []
    for i, j in enumerate(cal.joints):

        def units(q: float, j: JointCalibration = j) -> float:
            return j.center + j.units_per_rad * (j.direction * q + j.offset_rad)

        name = JOINT_NAMES[i]
        for pose, q in poses.items():
            if not j.min_units <= units(q[i]) <= j.max_units:
                outside[pose].append(
                    f"{name} {q[i]:+.2f} rad -> {units(q[i]):.0f} "
                    f"(servo {j.min_units:.0f}..{j.max_units:.0f})"
                )
        ends = sorted(units(q) for q in (limits.lower[i], limits.upper[i]))
        if ends[0] < j.min_units or ends[1] > j.max_units:
            clamped.append(f"{name} {ends[0]:.0f}..{ends[1]:.0f}")
    for pose, joints in outside.items():
        if joints:
            found.append(
                fail(
                    "calibration",
                    f"{where}: the {pose} pose is outside the servos' range ({unit}): "
                    f"{'; '.join(joints)}; set offset_rad and direction (calibration tool "
                    "`zero`) or re-seat the horns",
                )
            )
    if clamped:
        found.append(
            warn(
                "calibration",
                f"{where}: joint ranges beyond the servos' ({unit}): {', '.join(clamped)}; "
                "targets there are held at the servo's end",
            )
        )
    if not found:
        found.append(
            ok(
                "calibration",
                f"{where}: {cal.kind}; the sit and stand poses and the joint ranges fit",
            )
        )
    return found
