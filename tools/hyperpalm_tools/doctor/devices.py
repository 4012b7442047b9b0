"""Camera drivers and devices: the RealSense SDK, libusb under it, and V4L2 devices."""

from __future__ import annotations

import ctypes
import ctypes.util
import glob

from hyperpalm_tools.doctor import Finding, fail, ok, warn


def camera_drivers() -> set[str]:
    """The camera drivers the settings here name explicitly (environment or config file), for
    the operator's and the robot's camera; a default is no promise that a camera is fitted."""
    from hyperpalm_runtime import manifest

    drivers: set[str] = set()
    for name in ("camera", "robot_camera"):
        spec = manifest.by_name().get(name)
        if spec is None:
            continue
        try:
            settings = spec.settings_class()()
        except ValueError:
            continue  # the configuration check names the mistake
        if "driver" in settings.model_fields_set:
            drivers.add(str(settings.model_dump()["driver"]))
    return drivers


def check_realsense(drivers: set[str]) -> Finding:
    """pyrealsense2 imports (it needs libusb-1.0 to load)."""
    needed = "realsense" in drivers
    try:
        import pyrealsense2  # type: ignore[import-not-found,unused-ignore]
    except ImportError as exc:
        text = f"pyrealsense2 does not import ({exc})"
        if needed:
            return fail("realsense", f"{text}: install the camera's realsense extra and libusb")
        return warn("realsense", f"{text}; only a D435 needs it (the demo source does not)")
    version = getattr(pyrealsense2, "__version__", "")
    return ok("realsense", f"pyrealsense2 {version}".strip())


def check_libusb(drivers: set[str]) -> Finding:
    name = ctypes.util.find_library("usb-1.0")
    try:
        ctypes.CDLL(name or "libusb-1.0.so.0")
    except OSError:
        text = "libusb-1.0 is not loadable (apt install libusb-1.0-0)"
        return fail("libusb", text) if "realsense" in drivers else warn("libusb", text)
    return ok("libusb", name or "libusb-1.0.so.0")


def check_video_devices(drivers: set[str], pattern: str = "/dev/video*") -> Finding:
    devices = sorted(glob.glob(pattern))
    if devices:
        return ok("video devices", ", ".join(devices))
    text = f"no {pattern}"
    if drivers & {"webcam", "realsense"}:
        hint = "plug the camera in (in a container: map the device)"
        return fail(
            "video devices", f"{text} but the {'/'.join(sorted(drivers))} driver wants one: {hint}"
        )
    return warn("video devices", f"{text}: fine for the demo source and recordings")
