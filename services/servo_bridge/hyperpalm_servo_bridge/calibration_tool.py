"""Calibration command: write a starting file, zero the offsets, and move one joint at a time.

    python -m hyperpalm_servo_bridge.calibration_tool init --driver feetech --out robot.toml
    python -m hyperpalm_servo_bridge.calibration_tool read --driver feetech \
        --calibration robot.toml
    python -m hyperpalm_servo_bridge.calibration_tool zero --driver feetech \
        --calibration robot.toml --pose stand
    python -m hyperpalm_servo_bridge.calibration_tool move --driver feetech \
        --calibration robot.toml --joint fl_hip --to 0.2
    python -m hyperpalm_servo_bridge.calibration_tool sweep --driver pca9685 \
        --calibration robot.toml --joint fl_lower --amplitude 0.15

Run it with the bridge stopped and the robot on a stand, legs free. It bypasses the bus,
not the limits: targets are clamped to the joint limits and speed is capped at 1 rad/s.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from hyperpalm_schemas import JOINT_NAMES
from hyperpalm_servo_bridge.calibration import (
    RobotCalibration,
    default_calibration,
    load_calibration,
    save_calibration,
)
from hyperpalm_servo_bridge.drivers.base import ServoDriver
from hyperpalm_servo_bridge.factory import build_driver
from hyperpalm_servo_bridge.limits import RobotLimits, robot_limits, sit_pose, stand_pose
from hyperpalm_servo_bridge.settings import ServoBridgeSettings

MAX_SPEED_RPS = 1.0
log = logging.getLogger("hyperpalm.servo_bridge.calibration_tool")


def named_pose(name: str) -> np.ndarray:
    return {"stand": stand_pose, "sit": sit_pose, "zero": lambda: np.zeros(12)}[name]()


def zero_offsets(cal: RobotCalibration, measured: np.ndarray, pose: np.ndarray) -> RobotCalibration:
    """Offsets that make ``measured`` (read with ``cal``) read as ``pose`` instead."""
    sign = np.array([j.direction for j in cal.joints], dtype=np.float64)
    old = np.array([j.offset_rad for j in cal.joints])
    servo_rad = sign * measured + old
    new = servo_rad - sign * pose
    if np.any(np.abs(new) > np.pi):
        raise ValueError("offsets beyond ±pi: is the robot really in that pose?")
    return cal.with_offsets(new)


def move_joint(
    driver: ServoDriver,
    limits: RobotLimits,
    start: np.ndarray,
    joint: int,
    target: float,
    speed_rps: float = 0.3,
    rate_hz: float = 50.0,
    sleep: Callable[[float], None] = time.sleep,
) -> np.ndarray:
    """Move one joint from ``start`` to ``target`` at a constant slow speed; the rest hold."""
    goal = float(np.clip(target, limits.lower[joint], limits.upper[joint]))
    if goal != target:
        log.warning(
            "%s: %.3f is outside the limits, moving to %.3f", JOINT_NAMES[joint], target, goal
        )
    q = np.clip(start, limits.lower, limits.upper)
    if np.any(q != start):
        raise ValueError("the measured pose is outside the joint limits; fix the calibration first")
    step = min(speed_rps, MAX_SPEED_RPS) / rate_hz
    driver.write_positions(q)
    driver.set_torque(True)
    while abs(q[joint] - goal) > 1e-9:
        q[joint] += float(np.clip(goal - q[joint], -step, step))
        driver.write_positions(q)
        sleep(1.0 / rate_hz)
    return q


def _settings(args: argparse.Namespace) -> ServoBridgeSettings:
    extra = {k: v for k in ("port", "baudrate", "i2c_bus") if (v := getattr(args, k)) is not None}
    return ServoBridgeSettings(driver=args.driver, calibration_file=args.calibration, **extra)


def _start_pose(driver: ServoDriver, assume: str) -> np.ndarray:
    q = driver.read_positions()
    if q is None:
        print(f"{driver.name} cannot read positions: assuming the robot is in the {assume} pose")
        return named_pose(assume)
    return q


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hyperpalm_servo_bridge.calibration_tool")
    p.add_argument("command", choices=["init", "read", "zero", "move", "sweep"])
    p.add_argument(
        "--driver", required=True, choices=["pca9685", "feetech", "dynamixel", "dry-run"]
    )
    p.add_argument("--calibration", type=Path, help="calibration file to use (.toml or .json)")
    p.add_argument("--out", type=Path, help="where init/zero write the file")
    p.add_argument("--port")
    p.add_argument("--baudrate", type=int)
    p.add_argument("--i2c-bus", type=int, dest="i2c_bus")
    p.add_argument("--pose", default="stand", choices=["stand", "sit", "zero"])
    p.add_argument("--assume", default="sit", choices=["stand", "sit", "zero"])
    p.add_argument("--joint", choices=JOINT_NAMES)
    p.add_argument("--to", type=float, help="move: joint angle in rad")
    p.add_argument("--amplitude", type=float, default=0.15, help="sweep: rad either side")
    p.add_argument("--speed", type=float, default=0.3, help="rad/s, at most 1.0")
    p.add_argument("--hold", action="store_true", help="keep torque on when done")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(message)s")

    if args.command == "init":
        out = args.out or Path(f"calibration-{args.driver}.toml")
        save_calibration(default_calibration(args.driver), out)
        print(f"wrote {out}: nominal centres, edit ids/directions, then run 'zero'")
        return 0
    if args.driver != "dry-run" and args.calibration is None:
        p.error("--calibration is required")
    driver = build_driver(_settings(args))
    driver.open()
    try:
        return _run(args, driver)
    finally:
        if not args.hold:
            driver.set_torque(False)
        driver.close()


def _run(args: argparse.Namespace, driver: ServoDriver) -> int:
    if args.command in ("read", "zero"):
        driver.set_torque(False)
        q = driver.read_positions()
        if q is None:
            print(f"{args.driver} cannot read positions; zero a PWM robot by editing offsets")
            return 1
        for name, value in zip(JOINT_NAMES, q, strict=True):
            print(f"{name:10s} {value:+.4f} rad")
        if args.command == "zero":
            cal = zero_offsets(load_calibration(args.calibration), q, named_pose(args.pose))
            out = args.out or args.calibration
            save_calibration(cal, out)
            print(f"wrote {out}: the pose now reads as '{args.pose}'")
        return 0
    if args.joint is None:
        print("--joint is required for move and sweep", file=sys.stderr)
        return 2
    j = JOINT_NAMES.index(args.joint)
    limits = robot_limits()
    q = _start_pose(driver, args.assume)
    if args.command == "move":
        if args.to is None:
            print("--to is required for move", file=sys.stderr)
            return 2
        q = move_joint(driver, limits, q, j, args.to, args.speed)
    else:
        centre = float(q[j])
        for target in (centre + args.amplitude, centre - args.amplitude, centre):
            q = move_joint(driver, limits, q, j, target, args.speed)
            time.sleep(0.5)
    measured = driver.read_positions()
    print(f"{args.joint}: commanded {q[j]:+.4f} rad", end="")
    print(f", measured {measured[j]:+.4f} rad" if measured is not None else "")
    return 0


if __name__ == "__main__":
    sys.exit(main())
