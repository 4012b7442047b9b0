"""Camera frames for the browser: JPEG at a capped rate, re-encoded only when needed."""

from __future__ import annotations

import cv2
import numpy as np

from hyperpalm_schemas import ColorFrame


class FrameGate:
    """Passes at most ``fps`` frames per second of one camera, as JPEG bytes.

    JPEG frames (the robot's camera link) pass through untouched; raw BGR frames (the hand
    camera) are downscaled to ``max_width`` and encoded, which costs a few ms per frame, so
    frames are gated *before* encoding.
    """

    def __init__(self, fps: float, quality: int = 70, max_width: int = 640) -> None:
        self.period_ns = int(1e9 / fps)
        self.quality = quality
        self.max_width = max_width
        self._next_ns = 0
        self.sent = 0
        self.skipped = 0

    def offer(self, frame: ColorFrame, now_ns: int) -> bytes | None:
        """The frame as JPEG if it is time for the next one, else None."""
        if now_ns < self._next_ns:
            self.skipped += 1
            return None
        # Schedule from the previous slot so the average rate holds despite tick jitter.
        first = self._next_ns == 0
        nxt = now_ns if first else max(self._next_ns, now_ns - self.period_ns // 2)
        self._next_ns = nxt + self.period_ns
        self.sent += 1
        if frame.encoding == "jpeg":
            assert frame.jpeg is not None
            return frame.jpeg.tobytes()
        assert frame.image is not None
        return encode_jpeg(frame.image, self.quality, self.max_width)


def encode_jpeg(image: np.ndarray, quality: int, max_width: int) -> bytes:
    """BGR pixels to JPEG, downscaled (keeping the aspect ratio) to at most max_width.

    OpenCV, as the operator side has it and it is about twice as fast as Pillow here; the
    robot side, which installs no OpenCV, encodes with Pillow
    (``hyperpalm_robot.jpeg``).
    """
    h, w = image.shape[:2]
    if w > max_width:
        size = (max_width, round(h * max_width / w))
        image = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
    ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise ValueError("JPEG encoding failed")
    return buf.tobytes()
