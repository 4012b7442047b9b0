"""Camera drivers behind one small interface, chosen by name."""

from hyperpalm_camera.drivers.base import OpenedDriver, create_driver, register
from hyperpalm_camera_drivers.base import CameraDriver, DriverUnavailable

__all__ = ["CameraDriver", "DriverUnavailable", "OpenedDriver", "create_driver", "register"]
