"""Configuration mistakes, as a user meets them: the real entry points in child processes.

Each mistake ends the process with one line on stderr naming the setting, exit code 2 and no
traceback; ``hyperpalm --help`` works whatever the environment holds.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import uuid
from pathlib import Path

import pytest

from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.testing import free_port, loopback_router, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import keys


def clean_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("HYPERPALM_")}
    if "HYPERPALM_DATA" in os.environ:
        env["HYPERPALM_DATA"] = os.environ["HYPERPALM_DATA"]
    return env | {"HYPERPALM_REALTIME": "false"} | extra


def run(module: str, *args: str, **env: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", module, *args],
        env=clean_env(**env),
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )


def one_line_exit(out: subprocess.CompletedProcess[str], *expected: str) -> str:
    assert out.returncode == 2, (out.returncode, out.stderr[-2000:])
    assert "Traceback" not in out.stderr, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    for text in expected:
        assert text in lines[0], lines[0]
    return lines[0]


def test_a_misspelt_service_variable_names_the_right_one() -> None:
    out = run("hyperpalm_gesture", HYPERPALM_GESTURE_TRESHOLD="0.5")
    line = one_line_exit(out, "HYPERPALM_GESTURE_TRESHOLD", "HYPERPALM_GESTURE_THRESHOLD")
    assert line.startswith("hyperpalm-gesture: ")


def test_a_misspelt_toml_key_names_the_right_one(tmp_path: Path) -> None:
    cfg = tmp_path / "hyperpalm.toml"
    cfg.write_text("[gesture]\ntreshold = 0.5\n")
    out = run("hyperpalm_gesture", HYPERPALM_CONFIG=str(cfg))
    one_line_exit(out, "[gesture] treshold", str(cfg), "did you mean threshold?")


def test_a_missing_config_file_is_an_error(tmp_path: Path) -> None:
    missing = tmp_path / "nope.toml"
    out = run("hyperpalm_modes", HYPERPALM_CONFIG=str(missing))
    one_line_exit(out, f"HYPERPALM_CONFIG={missing}: no such file")


@pytest.mark.parametrize(
    ("module", "env", "expected"),
    [
        ("hyperpalm_modes", {"HYPERPALM_MODES_VX_MAX": "0.9"}, "HYPERPALM_MODES_VX_MAX=0.9"),
        (
            "hyperpalm_robot_camera",
            {"HYPERPALM_ROBOT_CAMERA_DRIVER": "usb"},
            "HYPERPALM_ROBOT_CAMERA_DRIVER=usb",
        ),
        ("hyperpalm_console", {"HYPERPALM_CONSOLE_PORT": "70000"}, "HYPERPALM_CONSOLE_PORT=70000"),
        ("hyperpalm_pose", {"HYPERPALM_ROBOT": "bad/robot"}, "HYPERPALM_ROBOT=bad/robot"),
        (
            "hyperpalm_servo_bridge",
            {"HYPERPALM_SERVO_BRIDGE_DRIVER": "pca9685"},
            "needs HYPERPALM_SERVO_BRIDGE_CALIBRATION_FILE",
        ),
        (
            "hyperpalm_servo_bridge",
            {"HYPERPALM_SERVO_BRIDGE_DRIVER": "feetec"},
            "HYPERPALM_SERVO_BRIDGE_DRIVER=feetec",
        ),
    ],
)
def test_bad_values_are_one_line_naming_the_setting(
    module: str, env: dict[str, str], expected: str
) -> None:
    one_line_exit(run(module, **env), expected)


def test_a_bad_calibration_file_is_one_line(tmp_path: Path) -> None:
    cal = tmp_path / "robot.toml"
    cal.write_text('robot = "hp1"\nkind = "ticks"\n')
    out = run(
        "hyperpalm_servo_bridge",
        HYPERPALM_SERVO_BRIDGE_DRIVER="feetech",
        HYPERPALM_SERVO_BRIDGE_CALIBRATION_FILE=str(cal),
    )
    one_line_exit(out, f"HYPERPALM_SERVO_BRIDGE_CALIBRATION_FILE={cal}: joints")


BROKEN = {
    "HYPERPALM_ZENOH_CONNECT": '["tcp/127.0.0.1:7447"',
    "HYPERPALM_ZENOH_CONECT": "tcp/127.0.0.1:7447",
    "HYPERPALM_ROBOT": "bad/robot",
    "HYPERPALM_CONFIG": "/no/such/hyperpalm.toml",
    "HYPERPALM_GESTURE_TRESHOLD": "2",
}


@pytest.mark.parametrize(("name", "value"), BROKEN.items())
def test_help_always_works_and_commands_say_what_is_wrong(name: str, value: str) -> None:
    helped = run("hyperpalm_tools", "--help", **{name: value})
    assert helped.returncode == 0 and "usage: hyperpalm" in helped.stdout, helped.stderr
    sub = run("hyperpalm_tools", "certs", "--help", **{name: value})
    assert sub.returncode == 0, sub.stderr
    if name.startswith("HYPERPALM_GESTURE_"):
        return  # `keys` reads only the runtime's settings
    one_line_exit(run("hyperpalm_tools", "keys", **{name: value}), name)


def test_up_checks_every_service_before_starting_any() -> None:
    out = run(
        "hyperpalm_tools",
        "up",
        "--no-router",
        "--duration",
        "30",
        HYPERPALM_MODES_CONFIRM_FRAMS="3",
    )
    line = one_line_exit(out, "modes: HYPERPALM_MODES_CONFIRM_FRAMS", "CONFIRM_FRAMES")
    assert line.startswith("hyperpalm up: ")
    assert out.stdout == ""  # nothing was launched


class Child:
    """A service process whose stderr lines are collected as they come."""

    def __init__(self, module: str, env: dict[str, str]) -> None:
        self.lines: list[str] = []
        self.p = subprocess.Popen(
            [sys.executable, "-m", module],
            env=clean_env(**env),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            stdin=subprocess.DEVNULL,
            text=True,
        )
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.p.stderr is not None
        for line in self.p.stderr:
            self.lines.append(line)

    def said(self, text: str) -> bool:
        return any(text in line for line in self.lines)

    def stop(self) -> None:
        self.p.terminate()
        try:
            self.p.wait(10)
        except subprocess.TimeoutExpired:
            self.p.kill()
            self.p.wait()


@pytest.mark.parametrize("mode", ["peer", "client"])
def test_a_service_without_its_router_says_so_and_joins_when_it_comes(mode: str) -> None:
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"  # a plain string, not a JSON list
    robot = "cfg" + uuid.uuid4().hex[:6]
    child = Child(
        "hyperpalm_pose",
        {
            "HYPERPALM_ZENOH_CONNECT": endpoint,
            "HYPERPALM_ZENOH_MODE": mode,
            "HYPERPALM_ROBOT": robot,
        },
    )
    try:
        assert wait_for(lambda: child.said(f"cannot reach a router at {endpoint}"), 30.0), (
            child.lines
        )
        assert child.p.poll() is None, "it gave up"
        with loopback_router(port):
            bus = ZenohBus(RuntimeSettings(robot=robot, zenoh_connect=[endpoint]))
            try:
                alive = keys.alive_key(robot, "pose")
                assert wait_for(lambda: alive in bus.alive(alive), 30.0), child.lines
            finally:
                bus.close()
    finally:
        child.stop()
