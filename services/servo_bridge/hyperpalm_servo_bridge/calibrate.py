"""``hyperpalm calibrate``: a guided servo calibration, one joint at a time.

For each joint (JOINT_NAMES order) the flow moves the joint slowly from the start pose
(stand or sit) by a small positive step and back, asks whether it moved in the positive sense
(no flips the direction), then lets the operator nudge the zero (``+`` / ``-`` by the step,
or a typed offset in degrees) until the joint sits at its reference pose. An offset (or flip)
that would put the robot description's joint range outside the servo's range is refused.
At the end the file is written beside ``--out`` under a temporary name, loaded back with the
bridge's loader, checked with the doctor's calibration check, and only then moved into place:
Ctrl-C, end of input or a failed check leave no file.

Run it with the bridge stopped and the robot on a stand, legs free. ``--driver sim`` or
``dry-run`` runs the whole flow without hardware; ``--answers FILE`` (one answer per line) or
piped stdin scripts it; ``--yes`` accepts every direction and zero as they are.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from hyperpalm_schemas import JOINT_NAMES
from hyperpalm_servo_bridge.calibration import (
    JointCalibration,
    RobotCalibration,
    default_calibration,
    load_calibration,
    save_calibration,
)
from hyperpalm_servo_bridge.drivers.base import ServoDriver
from hyperpalm_servo_bridge.limits import RobotLimits, robot_limits, sit_pose, stand_pose

Ask = Callable[[str], str]
KIND_OF_DRIVER = {"pca9685": "pwm", "feetech": "ticks", "dynamixel": "ticks"}
HINT = {
    "hip": "the leg swings sideways (abduction, the description's positive hip sense)",
    "upper": "the thigh swings (the description's positive upper-leg sense)",
    "lower": "the knee bends (the description's positive lower-leg sense)",
}


class Refused(ValueError):
    """A change that would put the joint's range outside the servo's range."""


def _units(j: JointCalibration, q: float) -> float:
    return j.center + j.units_per_rad * (j.direction * q + j.offset_rad)


def range_problem(
    j: JointCalibration, lower: float, upper: float, poses: tuple[float, ...] = ()
) -> str | None:
    """Why ``j`` cannot drive the joint range [lower, upper] rad, or None if it can.

    A servo whose span is narrower than the joint's range (a 180° hobby servo on a 184° thigh)
    cannot hold all of it; then only the ``poses`` the bridge commands (sit, stand) must fit."""
    ends = sorted(_units(j, q) for q in (lower, upper))
    span = j.max_units - j.min_units
    if ends[1] - ends[0] <= span:
        if ends[0] < j.min_units or ends[1] > j.max_units:
            return (
                f"{j.name}: the joint range {math.degrees(lower):+.1f}..{math.degrees(upper):+.1f}°"
                f" needs {ends[0]:.0f}..{ends[1]:.0f}, the servo has "
                f"{j.min_units:.0f}..{j.max_units:.0f}"
            )
        return None
    for q in poses:
        if not j.min_units <= _units(j, q) <= j.max_units:
            return (
                f"{j.name}: the pose angle {math.degrees(q):+.1f}° needs {_units(j, q):.0f}, "
                f"the servo has {j.min_units:.0f}..{j.max_units:.0f}"
            )
    return None


def with_joint(
    cal: RobotCalibration,
    i: int,
    limits: RobotLimits,
    poses: tuple[float, ...] = (),
    **update: Any,
) -> RobotCalibration:
    """``cal`` with joint ``i`` changed; Refused if its range would leave the servo's."""
    joint = cal.joints[i].model_copy(update=update)
    if abs(joint.offset_rad) > math.pi:
        raise Refused(
            f"{joint.name}: offset {math.degrees(joint.offset_rad):+.1f}° is beyond ±180°"
        )
    problem = range_problem(joint, float(limits.lower[i]), float(limits.upper[i]), poses)
    if problem is not None:
        raise Refused(problem)
    joints = (*cal.joints[:i], joint, *cal.joints[i + 1 :])
    return RobotCalibration(robot=cal.robot, kind=cal.kind, joints=joints)


def glide(
    driver: ServoDriver,
    q: np.ndarray,
    joint: int,
    target: float,
    speed_rps: float,
    sleep: Callable[[float], None],
    rate_hz: float = 50.0,
) -> np.ndarray:
    """Move one joint of ``q`` to ``target`` at ``speed_rps`` (the others hold); the new pose."""
    q = q.copy()
    step = speed_rps / rate_hz
    while abs(q[joint] - target) > 1e-9:
        q[joint] += float(np.clip(target - q[joint], -step, step))
        driver.write_positions(q)
        sleep(1.0 / rate_hz)
    return q


def _use(driver: ServoDriver, cal: RobotCalibration) -> None:
    """Hardware drivers convert with the calibration being edited (sim and dry-run need none)."""
    if hasattr(driver, "calibration"):
        driver.calibration = cal


def _yes(answer: str) -> bool | None:
    a = answer.strip().lower()
    if a in ("", "y", "yes"):
        return True
    if a in ("n", "no"):
        return False
    return None


def calibrate_joint(
    driver: ServoDriver,
    cal: RobotCalibration,
    i: int,
    pose: np.ndarray,
    limits: RobotLimits,
    ask: Ask,
    say: Callable[[str], None],
    move_rad: float,
    step_rad: float,
    speed_rps: float,
    sleep: Callable[[float], None],
) -> RobotCalibration:
    """The direction check and zero nudge for joint ``i``; the updated calibration."""
    name = JOINT_NAMES[i]
    poses = (float(sit_pose()[i]), float(stand_pose()[i]), float(pose[i]))
    kind = name.rsplit("_", 1)[-1]
    target = float(np.clip(pose[i] + move_rad, limits.lower[i], limits.upper[i]))
    say(f"\n[{i + 1}/12] {name}: moving {math.degrees(target - pose[i]):+.1f}° and back")
    glide(
        driver,
        glide(driver, pose, i, target, speed_rps, sleep),
        i,
        float(pose[i]),
        speed_rps,
        sleep,
    )
    while (
        moved := _yes(ask(f"{name}: did it move so that {HINT.get(kind, 'positive')}? [Y/n] "))
    ) is None:
        say("answer y or n")
    if not moved:
        try:
            cal = with_joint(cal, i, limits, poses, direction=-cal.joints[i].direction)
            say(f"{name}: direction flipped to {cal.joints[i].direction:+d}")
        except Refused as exc:
            say(f"refused: {exc}")
        _use(driver, cal)
        driver.write_positions(pose)
    ref = math.degrees(float(pose[i]))
    while True:
        off = math.degrees(cal.joints[i].offset_rad)
        answer = ask(
            f"{name}: zero offset {off:+.2f}°; is it at its reference ({ref:+.1f}°)? "
            f"[Enter = yes, + / - = {math.degrees(step_rad):.1f}°, or an offset in degrees] "
        ).strip()
        if answer.lower() in ("", "y", "yes", "ok"):
            return cal
        if answer and (set(answer) <= {"+"} or set(answer) <= {"-"}):
            new = cal.joints[i].offset_rad + (1 if answer[0] == "+" else -1) * step_rad * len(
                answer
            )
        else:
            try:
                new = math.radians(float(answer))
            except ValueError:
                say("type +, -, a number of degrees, or Enter")
                continue
        try:
            cal = with_joint(cal, i, limits, poses, offset_rad=new)
        except Refused as exc:
            say(f"refused: {exc}")
            continue
        _use(driver, cal)
        driver.write_positions(pose)


def run_flow(
    driver: ServoDriver,
    cal: RobotCalibration,
    pose: np.ndarray,
    ask: Ask,
    say: Callable[[str], None] = print,
    move_rad: float = math.radians(10.0),
    step_rad: float = math.radians(1.0),
    speed_rps: float = 0.3,
    sleep: Callable[[float], None] = time.sleep,
) -> RobotCalibration:
    """Every joint in turn, from ``pose``; the finished calibration (not yet written)."""
    limits = robot_limits()
    for i in range(len(JOINT_NAMES)):
        poses = (float(sit_pose()[i]), float(stand_pose()[i]))
        problem = range_problem(
            cal.joints[i], float(limits.lower[i]), float(limits.upper[i]), poses
        )
        if problem is not None:
            say(f"note: the starting file does not fit: {problem}")
    _use(driver, cal)
    q = np.clip(pose, limits.lower, limits.upper)
    driver.write_positions(q)
    driver.set_torque(True)
    for i in range(len(JOINT_NAMES)):
        cal = calibrate_joint(
            driver, cal, i, q, limits, ask, say, move_rad, step_rad, speed_rps, sleep
        )
    return cal


def write_checked(
    cal: RobotCalibration, out: Path, robot: str = "hp1"
) -> list[tuple[str, str, str]]:
    """Write ``cal`` to ``out`` only if it loads back and passes the doctor's calibration check;
    the doctor's rows. On a failure nothing is left at ``out`` (or beside it)."""
    from hyperpalm_servo_bridge.doctor import check

    tmp = out.with_name(f".{out.stem}.partial{out.suffix}")
    try:
        save_calibration(cal, tmp)
        if load_calibration(tmp) != cal:
            raise ValueError(f"{tmp}: does not read back as written")
        rows = check(robot, tmp)
        rows = [(s, c, d.replace(str(tmp), str(out))) for s, c, d in rows]
        if not any(status == "FAIL" for status, _, _ in rows):
            os.replace(tmp, out)
        return rows
    finally:
        tmp.unlink(missing_ok=True)


def _answers(path: Path | None, yes: bool) -> Ask:
    if yes:
        return lambda prompt: (print(prompt + "y"), "")[1]
    if path is None:
        return input
    lines: Iterator[str] = iter(path.read_text().splitlines())

    def ask(prompt: str) -> str:
        try:
            answer = next(lines)
        except StopIteration:
            raise EOFError(f"{path}: out of answers") from None
        print(prompt + answer)
        return answer

    return ask


def cmd_calibrate(args: argparse.Namespace) -> int:
    from hyperpalm_servo_bridge.factory import build_driver
    from hyperpalm_servo_bridge.settings import ServoBridgeSettings

    overrides: dict[str, Any] = {"driver": args.driver} if args.driver else {}
    if args.calibration is not None:
        overrides["calibration_file"] = args.calibration
    settings = ServoBridgeSettings(**overrides)
    out: Path | None = args.out or settings.calibration_file
    if out is None:
        print(
            "hyperpalm calibrate: give --out (or set HYPERPALM_SERVO_BRIDGE_CALIBRATION_FILE)",
            file=sys.stderr,
        )
        return 2
    kind = KIND_OF_DRIVER.get(settings.driver, args.kind)
    if settings.calibration_file is not None and settings.calibration_file.is_file():
        start = load_calibration(settings.calibration_file)
    else:
        start = default_calibration("pca9685" if kind == "pwm" else "feetech")
        settings = settings.model_copy(update={"calibration_file": None})
    pose = stand_pose() if args.pose == "stand" else sit_pose(settings.sit_hip_height_m)
    if settings.driver in KIND_OF_DRIVER and settings.calibration_file is None:
        from hyperpalm_servo_bridge.drivers.base import create  # nominal start, no file yet

        extra = {"port": settings.port, "baudrate": settings.baudrate}
        if settings.driver == "pca9685":
            extra = {"i2c_bus": settings.i2c_bus, "address": settings.i2c_address}
        driver = create(settings.driver, calibration=start, **extra)
    else:
        driver = build_driver(settings)
    ask = _answers(args.answers, args.yes)
    driver.open()
    try:
        cal = run_flow(
            driver,
            start,
            pose,
            ask,
            move_rad=math.radians(args.move_deg),
            step_rad=math.radians(args.step_deg),
            speed_rps=min(args.speed, 1.0),
        )
    except (KeyboardInterrupt, EOFError) as exc:
        print(
            f"\nhyperpalm calibrate: stopped ({exc or type(exc).__name__}); {out} not written",
            file=sys.stderr,
        )
        return 130 if isinstance(exc, KeyboardInterrupt) else 1
    finally:
        driver.set_torque(False)
        driver.close()
    rows = write_checked(cal, out)
    for status, check_name, detail in rows:
        print(f"{status:4s} {check_name}: {detail}")
    if any(status == "FAIL" for status, _, _ in rows):
        print(f"hyperpalm calibrate: the doctor's check failed; {out} not written", file=sys.stderr)
        return 1
    print(f"wrote {out}")
    return 0


def add_parsers(sub: Any) -> None:
    """``hyperpalm calibrate`` (registered by the CLI through ``hyperpalm.commands``)."""
    p = sub.add_parser("calibrate", help="guided servo calibration, one joint at a time")
    p.add_argument("--driver", help="servo driver (default: the servo bridge's setting)")
    p.add_argument("--calibration", type=Path, help="file to start from (default: nominal)")
    p.add_argument(
        "--out", type=Path, help="file to write (default: the settings' calibration_file)"
    )
    p.add_argument(
        "--kind",
        choices=["pwm", "ticks"],
        default="ticks",
        help="units for sim / dry-run (hardware drivers imply theirs)",
    )
    p.add_argument(
        "--pose", choices=["stand", "sit"], default="stand", help="start and reference pose"
    )
    p.add_argument("--move-deg", type=float, default=10.0, help="test move per joint")
    p.add_argument("--step-deg", type=float, default=1.0, help="zero nudge per + or -")
    p.add_argument("--speed", type=float, default=0.3, help="rad/s, at most 1.0")
    p.add_argument("--answers", type=Path, help="scripted answers, one per line")
    p.add_argument("--yes", action="store_true", help="accept every direction and zero as is")
    p.set_defaults(func=cmd_calibrate)


def main(argv: list[str] | None = None) -> int:
    """``python -m hyperpalm_servo_bridge.calibrate [options]``: the robot image has no
    ``hyperpalm`` command, so the same flow runs from the module."""
    parser = argparse.ArgumentParser(prog="python -m hyperpalm_servo_bridge")
    add_parsers(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["calibrate", *(sys.argv[1:] if argv is None else argv)])
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
