"""``hyperpalm doctor``: each check on real files, sockets, certificates and a loopback router."""

from __future__ import annotations

import datetime as dt
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from hyperpalm_gesture import doctor as gesture_doctor
from hyperpalm_runtime.clock import ClockSample
from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.testing import free_port, loopback_router, peer_settings
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_servo_bridge import doctor as bridge_doctor
from hyperpalm_servo_bridge.calibration import default_calibration, save_calibration
from hyperpalm_servo_bridge.service import ServoBridgeService
from hyperpalm_servo_bridge.settings import ServoBridgeSettings
from hyperpalm_tools.doctor import Finding, certs, devices, install, link, plugins, system
from hyperpalm_tools.security.certs import write_cert_set
from hyperpalm_tools.security.commands import write_link_configs


@pytest.fixture(autouse=True)
def clean_env(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in list(os.environ):
        if name.startswith("HYPERPALM_") and name != "HYPERPALM_DATA":
            monkeypatch.delenv(name)


def statuses(found: list[Finding] | list[tuple[str, str, str]]) -> list[str]:
    return [f.status if isinstance(f, Finding) else f[0] for f in found]


# --- packages, hand model, configuration ---------------------------------------------------


def test_packages_here_are_complete() -> None:
    found = install.check_packages()
    assert "FAIL" not in statuses(found), [f.line() for f in found]


def test_a_missing_dependency_is_a_fail(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    info = tmp_path / "hyperpalm_broken-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: hyperpalm-broken\nVersion: 0.1\n"
        "Requires-Dist: no-such-distribution-xyz>=1\n"
        "Requires-Dist: another-missing-one; extra == 'optional'\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    found = install.check_packages()
    failed = [f.detail for f in found if f.status == "FAIL"]
    assert failed and "no-such-distribution-xyz (for hyperpalm-broken)" in failed[0]
    assert "another-missing-one" not in failed[0]  # an extra's requirement is optional


def test_the_hand_model_must_be_there_and_intact(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    missing = tmp_path / "hand.task"
    monkeypatch.setenv("HYPERPALM_GESTURE_TASK_PATH", str(missing))
    (row,) = gesture_doctor.check()
    assert row[0] == "FAIL" and "make hand-model" in row[2]
    missing.write_bytes(b"not a zip")
    assert statuses(gesture_doctor.check()) == ["FAIL"]


def test_services_contribute_their_checks_through_entry_points() -> None:
    found = plugins.run_plugins("hp1", None)
    assert {f.check for f in found} >= {"hand model", "calibration"}


def test_configuration_mistakes_are_fails_and_stray_tables_warns(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert statuses(install.check_configuration()) == ["ok"]
    monkeypatch.setenv("HYPERPALM_MODES_VX_MAXX", "0.2")
    found = install.check_configuration()
    assert statuses(found) == ["FAIL"]
    assert "modes: HYPERPALM_MODES_VX_MAXX" in found[0].detail and "VX_MAX?" in found[0].detail
    monkeypatch.delenv("HYPERPALM_MODES_VX_MAXX")
    cfg = tmp_path / "hyperpalm.toml"
    cfg.write_text("[gestrue]\nthreshold = 0.5\n")
    monkeypatch.setenv("HYPERPALM_CONFIG", str(cfg))
    found = install.check_configuration()
    assert statuses(found) == ["warn"] and "did you mean gesture?" in found[0].detail


# --- camera ------------------------------------------------------------------------------


def test_only_a_named_camera_driver_makes_a_missing_device_a_fail(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert devices.camera_drivers() == set()  # defaults promise no camera
    monkeypatch.setenv("HYPERPALM_CAMERA_DRIVER", "webcam")
    assert devices.camera_drivers() == {"webcam"}
    pattern = str(tmp_path / "video*")
    assert devices.check_video_devices(set(), pattern).status == "warn"
    assert devices.check_video_devices({"webcam"}, pattern).status == "FAIL"
    (tmp_path / "video0").touch()
    f = devices.check_video_devices({"webcam"}, pattern)
    assert f.status == "ok" and "video0" in f.detail


def test_the_sdk_checks_never_fail_without_a_camera_named() -> None:
    assert devices.check_realsense(set()).status in ("ok", "warn")
    assert devices.check_libusb(set()).status in ("ok", "warn")
    for f in (devices.check_realsense({"realsense"}), devices.check_libusb({"realsense"})):
        assert f.status in ("ok", "FAIL")  # named: what is missing must be fixed


# --- router and clock ----------------------------------------------------------------------


def test_a_running_router_is_reachable_and_a_missing_one_fails() -> None:
    with loopback_router() as endpoint:
        found, reached = link.check_routers(peer_settings(endpoint), timeout_s=1.0)
        assert reached == 1 and statuses(found) == ["ok"]
    closed = f"tcp/127.0.0.1:{free_port()}"
    found, reached = link.check_routers(peer_settings(closed), timeout_s=1.0)
    assert reached == 0 and statuses(found) == ["FAIL"] and closed in found[0].detail
    found, _ = link.check_routers(RuntimeSettings(zenoh_mode="router"))
    assert statuses(found) == ["ok"] and "nothing to dial" in found[0].detail


def test_the_clock_offset_to_a_running_servo_bridge_is_measured() -> None:
    with loopback_router() as endpoint:
        robot_bus = ZenohBus(peer_settings(endpoint, robot="hpdoc"))
        bridge = ServoBridgeService(robot_bus, ServoBridgeSettings(driver="dry-run"))
        try:
            f = link.check_clock(lambda: ZenohBus(peer_settings(endpoint, robot="hpdoc")), 100.0)
        finally:
            bridge.close()
            robot_bus.close()
    assert f.status == "ok", f.line()
    assert "robot 'hpdoc'" in f.detail and "limit 100 ms" in f.detail


def test_no_robot_answering_is_a_warn() -> None:
    with loopback_router() as endpoint:
        f = link.check_clock(
            lambda: ZenohBus(peer_settings(endpoint, robot="nobody")), 100.0, within_s=1.0
        )
    assert f.status == "warn" and "not measured" in f.detail


@pytest.mark.parametrize(("offset_ms", "status"), [(5.0, "ok"), (-60.0, "warn"), (250.0, "FAIL")])
def test_the_offset_is_judged_against_the_modes_limit(offset_ms: float, status: str) -> None:
    f = link.judge_clock(ClockSample(offset_ms, 1.0), 100.0, "hp1")
    assert f.status == status
    if status != "ok":
        assert "NTP" in f.detail


# --- certificates ------------------------------------------------------------------------


def test_fresh_certificates_are_valid(tmp_path: Path) -> None:
    write_cert_set(tmp_path, "hp1")
    found = certs.check_certificates(certs.tls_files_in_dir(tmp_path))
    assert statuses(found) == ["ok"], [f.line() for f in found]
    write_link_configs(tmp_path, "robot.local")
    for role in ("robot", "operator", "observer"):
        files = certs.tls_files_in_config(tmp_path / f"{role}.json5")
        assert files["cert"] == [tmp_path.resolve() / f"{role}.pem"]
        assert statuses(certs.check_certificates(files)) == ["ok"]


def test_expired_and_expiring_certificates(tmp_path: Path) -> None:
    write_cert_set(tmp_path / "soon", "hp1", days=10)
    found = certs.check_certificates(certs.tls_files_in_dir(tmp_path / "soon"))
    assert "warn" in statuses(found) and "FAIL" not in statuses(found)
    assert any("expires in 9 days" in f.detail or "expires in 10 days" in f.detail for f in found)
    write_cert_set(tmp_path / "old", "hp1", days=400)
    later = dt.datetime.now(dt.UTC) + dt.timedelta(days=401)
    found = certs.check_certificates(certs.tls_files_in_dir(tmp_path / "old"), now=later)
    assert "FAIL" in statuses(found)
    assert any("expired" in f.detail and "hyperpalm certs --force" in f.detail for f in found)


def test_a_certificate_from_another_ca_or_a_wrong_key_fails(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    write_cert_set(a, "hp1")
    write_cert_set(b, "hp1")
    shutil.copy(b / "robot.pem", a / "robot.pem")  # robot.key of set a no longer matches it
    found = certs.check_certificates(certs.tls_files_in_dir(a))
    details = " | ".join(f.detail for f in found if f.status == "FAIL")
    assert "robot.pem is not signed by the CA" in details
    assert "robot.key does not match its certificate" in details


def test_a_readable_key_is_a_warn(tmp_path: Path) -> None:
    write_cert_set(tmp_path, "hp1")
    (tmp_path / "operator.key").chmod(0o644)
    found = certs.check_certificates(certs.tls_files_in_dir(tmp_path))
    assert statuses(found) == ["warn"] and "chmod 600" in found[0].detail


def test_no_tls_configured_is_fine() -> None:
    assert statuses(certs.check_certificates(None)) == ["ok"]


# --- calibration -------------------------------------------------------------------------


def test_calibration_against_the_description(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("HYPERPALM_SERVO_BRIDGE_DRIVER", "sim")
    assert statuses(bridge_doctor.check("hp1")) == ["ok"]  # the sim needs none
    monkeypatch.setenv("HYPERPALM_SERVO_BRIDGE_DRIVER", "feetech")
    found = bridge_doctor.check("hp1")
    assert statuses(found) == ["FAIL"] and "CALIBRATION_FILE" in found[0][2]
    ticks = tmp_path / "feetech.toml"
    save_calibration(default_calibration("feetech"), ticks)
    assert statuses(bridge_doctor.check("hp1", ticks)) == ["ok"]
    assert statuses(bridge_doctor.check("hp2", ticks)) == ["warn"]  # another robot's file
    pwm = tmp_path / "pca9685.toml"
    save_calibration(default_calibration("pca9685"), pwm)
    found = bridge_doctor.check("hp1", pwm)
    assert any("kind 'pwm', driver feetech needs 'ticks'" in f[2] for f in found)
    # a 180° servo with no offsets yet cannot reach the lower legs' sit angle
    monkeypatch.setenv("HYPERPALM_SERVO_BRIDGE_DRIVER", "pca9685")
    found = bridge_doctor.check("hp1", pwm)
    sit = [f[2] for f in found if f[0] == "FAIL"]
    assert len(sit) == 1 and "the sit pose" in sit[0] and "fl_lower" in sit[0]
    assert "fl_hip" not in sit[0]


# --- system ------------------------------------------------------------------------------


def test_realtime_is_never_a_fail_and_leaves_the_policy_ordinary() -> None:
    f = system.check_realtime()
    assert f.status in ("ok", "warn") and "SCHED_FIFO" in f.detail
    assert os.sched_getscheduler(0) == os.SCHED_OTHER


def test_shared_memory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    assert system.check_shared_memory(str(tmp_path / "nope")).status == "FAIL"
    free_mb = os.statvfs(tmp_path).f_bavail * os.statvfs(tmp_path).f_frsize / 1e6
    monkeypatch.setattr(system, "SHM_FAIL_MB", free_mb * 10)
    assert system.check_shared_memory(str(tmp_path)).status == "FAIL"
    monkeypatch.setattr(system, "SHM_FAIL_MB", 0.0)
    monkeypatch.setattr(system, "SHM_WARN_MB", free_mb * 10)
    assert system.check_shared_memory(str(tmp_path)).status == "warn"


# --- the command -------------------------------------------------------------------------


def doctor(*args: str, **env: str) -> subprocess.CompletedProcess[str]:
    base = {k: v for k, v in os.environ.items() if not k.startswith("HYPERPALM_")}
    return subprocess.run(
        [sys.executable, "-m", "hyperpalm_tools", "doctor", *args],
        env=base | env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_the_command_prints_one_line_per_finding_and_exits_on_fails(tmp_path: Path) -> None:
    write_cert_set(tmp_path, "hp1")
    with loopback_router() as endpoint:
        out = doctor("--certs", str(tmp_path), HYPERPALM_ZENOH_CONNECT=endpoint)
    lines = out.stdout.strip().splitlines()
    checks = {ln.split()[1] for ln in lines}
    assert {"packages", "configuration", "router", "clock", "certificates", "realtime"} <= checks
    assert all(ln.split()[0] in ("ok", "warn", "FAIL") for ln in lines), lines
    assert f"ok   router         {endpoint} reachable" in lines
    assert out.returncode == (1 if any(ln.startswith("FAIL") for ln in lines) else 0), out.stdout
    broken = doctor("--no-clock", HYPERPALM_GESTURE_TRESHOLD="0.5")
    assert broken.returncode == 1
    assert any(
        ln.startswith("FAIL configuration") and "HYPERPALM_GESTURE_THRESHOLD?" in ln
        for ln in broken.stdout.splitlines()
    ), broken.stdout
