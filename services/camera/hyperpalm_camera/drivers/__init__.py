"""Camera drivers behind one small interface, chosen by name."""

from hyperpalm_camera.drivers.base import (
    CameraDriver,
    DriverUnavailable,
    OpenedDriver,
    create_driver,
    register,
)

__all__ = ["CameraDriver", "DriverUnavailable", "OpenedDriver", "create_driver", "register"]
