"""Runs a driver on its own thread and keeps only the newest capture for the service.

Device drivers block in ``grab`` until the camera delivers; paced drivers (demo, playback)
are called on an absolute schedule of ``fps``, so the rate never drifts.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

from hyperpalm_camera_drivers.base import CameraDriver, Capture

log = logging.getLogger("hyperpalm.camera")


def next_deadline(deadline: float, now: float, period: float) -> float:
    """The next grab time on a fixed grid: late grabs do not push later ones back (no drift),
    but after a stall of over a period the grid restarts instead of bursting to catch up."""
    deadline += period
    if deadline < now - period:
        deadline = now
    return deadline


class FrameSource:
    """The newest capture not yet taken; ``threaded=False`` grabs inside ``poll`` (tests)."""

    def __init__(
        self,
        driver: CameraDriver,
        fps: float,
        threaded: bool = True,
        on_frame: Callable[[], None] | None = None,
    ) -> None:
        self.driver = driver
        self.period_s = 1.0 / fps
        self.threaded = threaded
        self.on_frame = on_frame
        self.captured = 0
        self.overwritten = 0
        self.grab_s = 0.0
        self._latest: Capture | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if threaded:
            self._thread = threading.Thread(target=self._run, name="camera-grab", daemon=True)
            self._thread.start()

    def poll(self) -> Capture | None:
        """The newest capture since the last poll, or None."""
        if not self.threaded:
            return self._grab()
        with self._lock:
            capture, self._latest = self._latest, None
        return capture

    def _grab(self) -> Capture | None:
        t0 = time.thread_time()
        try:
            capture = self.driver.grab()
        except Exception:
            log.exception("camera %s: grab failed", self.driver.name)
            capture = None
        self.grab_s += time.thread_time() - t0
        if capture is not None:
            self.captured += 1
        return capture

    def _run(self) -> None:
        deadline = time.monotonic()
        while not self._stop.is_set():
            if self.driver.paced:
                deadline = next_deadline(deadline, time.monotonic(), self.period_s)
                if self._stop.wait(max(0.0, deadline - time.monotonic())):
                    break
            capture = self._grab()
            if capture is None:
                if not self.driver.paced:
                    self._stop.wait(0.005)  # a driver that fails fast must not spin
                continue
            with self._lock:
                if self._latest is not None:
                    self.overwritten += 1
                self._latest = capture
            if self.on_frame is not None:
                self.on_frame()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self.driver.close()
