"""Driver selection: the environment variable, keyword arguments, and the default."""

from __future__ import annotations

import pytest

from hyperpalm_servo_bridge.factory import build_driver
from hyperpalm_servo_bridge.settings import ServoBridgeSettings


def test_driver_default_and_env_names(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("HYPERPALM_SERVO_BRIDGE_DRIVER", raising=False)
    assert ServoBridgeSettings().driver == "dry-run"
    monkeypatch.setenv("HYPERPALM_SERVO_BRIDGE_DRIVER", "feetech")
    assert ServoBridgeSettings().driver == "feetech"
    assert ServoBridgeSettings(driver="pca9685").driver == "pca9685"


def test_hardware_drivers_need_a_calibration_file() -> None:
    for name in ("pca9685", "feetech", "dynamixel"):
        with pytest.raises(ValueError, match="CALIBRATION_FILE"):
            build_driver(ServoBridgeSettings(driver=name, calibration_file=None))


def test_an_unknown_driver_is_a_settings_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("HYPERPALM_SERVO_BRIDGE_DRIVER", "pca9586")
    with pytest.raises(ValueError, match=r"unknown servo driver 'pca9586'.*pca9685"):
        ServoBridgeSettings()
