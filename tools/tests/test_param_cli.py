"""``hyperpalm param`` against running services over real Zenoh on loopback: list, get, set
(validated by the service's settings model, applied live), the servo bridge's tighten-only
safety limits, and save to the TOML config that the next start reads."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from collections.abc import Iterator
from pathlib import Path

import pytest

from hyperpalm_runtime.testing import loopback_router, peer_env, wait_for

pytestmark = pytest.mark.integration


def param(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    # A generous answer time: the services share two loaded cores with the tests.
    timeout = [] if "--timeout" in args else ["--timeout", "10"]
    return subprocess.run(
        [sys.executable, "-m", "hyperpalm_tools", "param", *args, *timeout],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )


@pytest.fixture(scope="module")
def services() -> Iterator[dict[str, str]]:
    pytest.importorskip("hyperpalm_modes")
    pytest.importorskip("hyperpalm_servo_bridge")
    with loopback_router() as endpoint:
        env = peer_env(endpoint) | {"HYPERPALM_REALTIME": "false", "HYPERPALM_CONFIG": ""}
        procs = [
            subprocess.Popen(
                [sys.executable, "-m", module],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            for module in ("hyperpalm_modes", "hyperpalm_servo_bridge")
        ]
        try:
            for name in ("modes", "servo_bridge"):

                def answers(name: str = name) -> bool:
                    return param(env, "get", name, "--timeout", "1").returncode == 0

                assert wait_for(answers, timeout_s=90, period_s=0.5), f"{name} never answered"
            yield env
        finally:
            for p in procs:
                p.terminate()
            for p in procs:
                p.wait(10)


def test_list_marks_the_live_settings(services: dict[str, str]) -> None:
    out = param(services, "list", "modes")
    assert out.returncode == 0, out.stderr
    lines = {line.split()[0]: line for line in out.stdout.splitlines()}
    assert lines["vx_gain"].endswith("(live)") and lines["turn_slew"].endswith("(live)")
    assert not lines["robot_x_axis"].endswith("(live)")


def test_set_then_get_a_gain(services: dict[str, str]) -> None:
    out = param(services, "set", "modes", "vx_gain", "3.0")
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["vx_gain", "3.0"]
    again = param(services, "get", "modes", "vx_gain")
    assert again.stdout.split() == ["vx_gain", "3.0"]


def test_an_invalid_value_is_refused_in_one_line(services: dict[str, str]) -> None:
    out = param(services, "set", "modes", "vx_max", "0.9")
    assert out.returncode == 1
    assert out.stderr.strip() == "modes: vx_max: Input should be less than or equal to 0.5"
    assert param(services, "get", "modes", "vx_max").stdout.split() == ["vx_max", "0.3"]


def test_bridge_safety_limits_only_tighten(services: dict[str, str]) -> None:
    tighter = param(services, "set", "servo_bridge", "max_speed_rps", "5.0")
    assert tighter.returncode == 0, tighter.stderr
    looser = param(services, "set", "servo_bridge", "max_speed_rps", "6.0")
    assert looser.returncode == 1 and "may only tighten while running" in looser.stderr
    off = param(services, "set", "servo_bridge", "max_target_age_ms", "0")
    assert off.returncode == 1 and "may only tighten" in off.stderr
    driver = param(services, "set", "servo_bridge", "driver", "pca9685")
    assert driver.returncode == 1 and "read at start only" in driver.stderr
    now = param(services, "get", "servo_bridge", "max_speed_rps")
    assert now.stdout.split() == ["max_speed_rps", "5.0"]


def test_save_writes_the_config_the_next_start_reads(
    services: dict[str, str], tmp_path: Path
) -> None:
    config = tmp_path / "hyperpalm.toml"
    config.write_text("[gait]\nstand_up_s = 1.5\n\n[modes]\nvx_gain = 1.0\nmax_age_s = 0.2\n")
    assert param(services, "set", "modes", "vy_gain", "1.5").returncode == 0
    out = param(services, "save", "modes", "--config", str(config))
    assert out.returncode == 0, out.stderr
    saved = tomllib.loads(config.read_text())
    assert saved["gait"] == {"stand_up_s": 1.5}  # other sections kept
    assert saved["modes"]["vy_gain"] == 1.5 and saved["modes"]["max_age_s"] == 0.2
    read = subprocess.run(
        [
            sys.executable,
            "-c",
            "from hyperpalm_modes.settings import ModesSettings; print(ModesSettings().vy_gain)",
        ],
        env={**os.environ, "HYPERPALM_CONFIG": str(config)},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert read.stdout.strip() == "1.5", read.stderr


def test_a_service_that_is_not_running_does_not_answer(services: dict[str, str]) -> None:
    out = param(services, "get", "gesture", "--timeout", "0.5")
    assert out.returncode == 1 and "no answer" in out.stderr
