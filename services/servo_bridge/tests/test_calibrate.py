"""``hyperpalm calibrate`` driven by scripted answers against the dry-run driver."""

from __future__ import annotations

import io
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hyperpalm_schemas import JOINT_NAMES
from hyperpalm_servo_bridge.calibrate import main, run_flow
from hyperpalm_servo_bridge.calibration import default_calibration, load_calibration
from hyperpalm_servo_bridge.doctor import check
from hyperpalm_servo_bridge.drivers import pca9685 as pca
from hyperpalm_servo_bridge.drivers.dry_run import DryRunDriver
from hyperpalm_servo_bridge.limits import stand_pose

FAST = ["--driver", "dry-run", "--speed", "1", "--move-deg", "2"]


@pytest.fixture(autouse=True)
def _dry_run_env(monkeypatch: pytest.MonkeyPatch) -> None:
    for key in list(os.environ):
        if key.startswith("HYPERPALM_"):
            monkeypatch.delenv(key)
    monkeypatch.setenv("HYPERPALM_SERVO_BRIDGE_DRIVER", "dry-run")


def answers_for(per_joint: dict[str, list[str]]) -> str:
    """Accept every joint (direction yes, zero as is) except those given."""
    lines: list[str] = []
    for name in JOINT_NAMES:
        lines += per_joint.get(name, ["y", ""])
    return "\n".join(lines) + "\n"


class CtrlC:
    """A terminal whose operator answers ``lines`` lines, then presses Ctrl-C."""

    def __init__(self, text: str, lines: int) -> None:
        self.text = io.StringIO(text)
        self.left = lines

    def readline(self, size: int = -1) -> str:
        if self.left == 0:
            raise KeyboardInterrupt
        self.left -= 1
        return self.text.readline(size)


def run(monkeypatch: pytest.MonkeyPatch, stdin: io.StringIO | CtrlC, *args: str) -> int:
    monkeypatch.setattr(sys, "stdin", stdin)
    return main([*FAST, *args])


def test_flip_and_nudge_are_written_and_pass_the_doctor(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "robot.toml"
    script = answers_for(
        {
            "fl_hip": ["n", ""],  # moved the wrong way: flip
            "fl_upper": ["y", "+", "++", "-", ""],  # +1 +2 -1 = +2°
            "rr_hip": ["y", "-3.5", ""],  # a typed offset
        }
    )
    assert run(monkeypatch, io.StringIO(script), "--out", str(out)) == 0
    cal = load_calibration(out)
    by_name = {j.name: j for j in cal.joints}
    assert by_name["fl_hip"].direction == -1
    assert by_name["fl_upper"].offset_rad == pytest.approx(math.radians(2.0))
    assert by_name["rr_hip"].offset_rad == pytest.approx(math.radians(-3.5))
    nominal = {j.name: j for j in default_calibration("feetech").joints}
    for name in set(JOINT_NAMES) - {"fl_hip", "fl_upper", "rr_hip"}:
        assert by_name[name] == nominal[name]
    rows = check("hp1", out)
    assert rows and all(status != "FAIL" for status, _, _ in rows), rows
    assert "wrote" in capsys.readouterr().out


def test_an_offset_that_puts_the_range_outside_the_servo_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "robot.json"
    script = answers_for({"fl_lower": ["y", "-179", "4", ""]})
    assert run(monkeypatch, io.StringIO(script), "--out", str(out)) == 0
    assert "refused: fl_lower" in capsys.readouterr().out
    lower = load_calibration(out).joints[JOINT_NAMES.index("fl_lower")]
    assert lower.offset_rad == pytest.approx(math.radians(4.0))  # the later, valid answer


def test_pwm_nominal_zero_fails_the_check_and_writes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "robot.toml"
    # a 180° hobby servo centred at 0° cannot reach the knee's sit angle: the doctor refuses
    assert run(monkeypatch, io.StringIO(answers_for({})), "--kind", "pwm", "--out", str(out)) == 1
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("stop", ["eof", "ctrl-c"])
def test_stopping_midway_leaves_no_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, stop: str
) -> None:
    out = tmp_path / "robot.toml"
    out.write_text("old contents\n")
    full = answers_for({"fl_hip": ["n", ""]})
    lines = 7
    stdin = (
        io.StringIO("\n".join(full.splitlines()[:lines]) + "\n")
        if stop == "eof"
        else CtrlC(full, lines)
    )
    code = run(monkeypatch, stdin, "--out", str(out))
    assert code == (1 if stop == "eof" else 130)
    assert out.read_text() == "old contents\n"
    assert [p.name for p in tmp_path.iterdir()] == ["robot.toml"]


def test_each_joint_moves_alone_and_returns() -> None:
    driver = DryRunDriver(initial_rad=stand_pose())
    pose = stand_pose()
    answers = iter(answers_for({}).splitlines())
    run_flow(
        driver,
        default_calibration("feetech"),
        pose,
        lambda _prompt: next(answers),
        say=lambda _msg: None,
        move_rad=math.radians(5.0),
        speed_rps=1.0,
        sleep=lambda _s: None,
    )
    commanded = np.array([q for torque, q in driver.history if torque])
    moved = np.abs(commanded - pose) > 1e-9
    assert np.all(moved.sum(axis=1) <= 1)  # never two joints off the pose at once
    for i in range(12):
        assert commanded[:, i].max() == pytest.approx(pose[i] + math.radians(5.0))
    np.testing.assert_allclose(driver.read_positions(), pose)


def test_the_cli_command_reads_piped_stdin(tmp_path: Path) -> None:
    out = tmp_path / "robot.toml"
    env = {k: v for k, v in os.environ.items() if not k.startswith("HYPERPALM_")}
    env["HYPERPALM_SERVO_BRIDGE_DRIVER"] = "dry-run"
    hyperpalm = Path(sys.executable).with_name("hyperpalm")
    done = subprocess.run(
        [str(hyperpalm), "calibrate", *FAST, "--out", str(out)],
        input=answers_for({"rl_upper": ["n", "+", ""]}),
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    rl = load_calibration(out).joints[JOINT_NAMES.index("rl_upper")]
    assert (rl.direction, rl.offset_rad) == (-1, pytest.approx(math.radians(1.0)))


def test_a_dry_run_against_the_sim_driver(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("mujoco")
    out = tmp_path / "robot.toml"
    monkeypatch.setenv("HYPERPALM_SERVO_BRIDGE_DRIVER", "sim")
    monkeypatch.setattr(sys, "stdin", io.StringIO(answers_for({"fr_upper": ["n", "-", ""]})))
    assert main(["--driver", "sim", "--speed", "1", "--move-deg", "2", "--out", str(out)]) == 0
    fr = load_calibration(out).joints[JOINT_NAMES.index("fr_upper")]
    assert (fr.direction, fr.offset_rad) == (-1, pytest.approx(math.radians(-1.0)))


class I2CRegisters:
    """A PCA9685's register file on a fake I2C bus (auto-increment block writes)."""

    def __init__(self) -> None:
        self.regs = [0] * 256
        self.regs[pca.MODE1] = 0x11

    def write_byte_data(self, i2c_addr: int, register: int, value: int) -> None:
        self.regs[register] = value

    def read_byte_data(self, i2c_addr: int, register: int) -> int:
        return self.regs[register]

    def write_i2c_block_data(self, i2c_addr: int, register: int, data: list[int]) -> None:
        self.regs[register : register + len(data)] = data

    def close(self) -> None:
        pass

    def channel(self, ch: int) -> tuple[int, bool]:
        """(off count, full off) of channel ``ch``."""
        r = self.regs[pca.LED0_ON_L + 4 * ch : pca.LED0_ON_L + 4 * ch + 4]
        return r[2] | (r[3] & 0x0F) << 8, bool(r[3] & pca.FULL)


def test_a_nudged_zero_reaches_the_pca9685_pulses() -> None:
    bus = I2CRegisters()
    cal = default_calibration("pca9685")
    driver = pca.Pca9685Driver(cal, bus=bus)
    driver.open()
    pose = stand_pose()
    answers = iter(answers_for({"fl_hip": ["y", "10", ""]}).splitlines())
    done = run_flow(
        driver,
        cal,
        pose,
        lambda _prompt: next(answers),
        say=lambda _msg: None,
        move_rad=math.radians(2.0),
        speed_rps=1.0,
        sleep=lambda _s: None,
    )
    assert done.joints[0].offset_rad == pytest.approx(math.radians(10.0))
    hip = JOINT_NAMES.index("fl_hip")
    want_us = 1500 + 2000 / math.pi * (pose[hip] + math.radians(10.0))
    period_us = 1e6 / (25e6 / (4096 * 122))
    off, full_off = bus.channel(cal.joints[hip].servo_id)
    assert not full_off
    assert off == round(want_us / period_us * 4096)
