"""The hand camera's driver registry, which builds one from settings.

``auto`` tries, in order: a RealSense (pyrealsense2 imports and a device is attached), then
a webcam (the device node exists and opens). If neither opens it falls back to the demo
source, loudly (a WARNING, and ``OpenedDriver.fallback`` for the service's health), so a
laptop still has frames; ``auto_fallback_demo = false`` makes it fail instead.
"""

from __future__ import annotations

import importlib
import logging
from collections.abc import Callable
from typing import NamedTuple

from hyperpalm_camera.settings import CameraSettings
from hyperpalm_camera_drivers.base import CameraDriver, DriverUnavailable
from hyperpalm_schemas.camera_model import Intrinsics

log = logging.getLogger("hyperpalm.camera")
AUTO_ORDER = ("realsense", "webcam")
AUTO_FALLBACK = "demo"


Factory = Callable[[CameraSettings], CameraDriver]
_FACTORIES: dict[str, str] = {
    "realsense": "hyperpalm_camera.drivers.devices",
    "webcam": "hyperpalm_camera.drivers.devices",
    "playback": "hyperpalm_camera.drivers.playback",
    "demo": "hyperpalm_camera.drivers.demo",
}
_REGISTRY: dict[str, Factory] = {}


def register(name: str) -> Callable[[Factory], Factory]:
    """Decorator: make a driver factory available under ``name``."""

    def add(factory: Factory) -> Factory:
        _REGISTRY[name] = factory
        return factory

    return add


def factory(name: str) -> Factory:
    """The factory for ``name``; modules are imported on demand so SDKs stay optional."""
    if name not in _REGISTRY and name in _FACTORIES:
        importlib.import_module(_FACTORIES[name])
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown camera driver {name!r}; known: {sorted(_FACTORIES)}") from None


class OpenedDriver(NamedTuple):
    """An open driver, its intrinsics, and why ``auto`` fell back to the demo ("" if not)."""

    driver: CameraDriver
    intrinsics: Intrinsics
    fallback: str = ""


def create_driver(settings: CameraSettings) -> OpenedDriver:
    """Build and open the configured driver (for ``auto``, the first camera that opens)."""
    if settings.driver != "auto":
        driver = factory(settings.driver)(settings)
        return OpenedDriver(driver, driver.open())
    failed: list[str] = []
    for name in AUTO_ORDER:
        driver = factory(name)(settings)
        try:
            intrinsics = driver.open()
        except DriverUnavailable as exc:
            log.info("camera auto: %s unavailable (%s)", name, exc)
            failed.append(f"{name}: {exc}")
            driver.close()
            continue
        log.info("camera auto: using %s", name)
        return OpenedDriver(driver, intrinsics)
    tried = "; ".join(failed)
    if not settings.auto_fallback_demo:
        raise DriverUnavailable(f"camera auto: no camera opened ({tried}); demo fallback is off")
    # A warning, not info: on a robot this means nobody's hand is in the loop. The frames are
    # marked synthetic either way; this is for the operator reading the log.
    log.warning(
        "camera auto: no camera opened (%s). THE SCRIPTED DEMO HAND IS DRIVING the pipeline, "
        "not a real hand. Pick the source with HYPERPALM_CAMERA_DRIVER=realsense or =webcam "
        "(or =demo to run the demo on purpose); HYPERPALM_CAMERA_AUTO_FALLBACK_DEMO=false "
        "makes auto fail instead of falling back.",
        tried,
    )
    driver = factory(AUTO_FALLBACK)(settings)
    return OpenedDriver(driver, driver.open(), fallback=tried)
