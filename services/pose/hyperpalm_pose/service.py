"""Pose service: pairs each frame's landmarks with that frame's depth, publishes the hand pose."""

from __future__ import annotations

import logging
import time
from collections import OrderedDict
from typing import ClassVar

import numpy as np

from hyperpalm_pose.crop import crop_to_hand
from hyperpalm_pose.estimator import PoseEstimator, PoseResult
from hyperpalm_pose.registry import create_estimator
from hyperpalm_pose.settings import PoseSettings
from hyperpalm_runtime import Bus, HyperpalmSettings, Service, run_service
from hyperpalm_schemas import CameraInfo, DepthFrame, HandLandmarks, HandPose, HealthStatus, keys
from hyperpalm_schemas.camera_model import Intrinsics

log = logging.getLogger("hyperpalm.pose")

REALTIME_PRIORITY = 9
"""SCHED_FIFO priority asked for where permitted (below the gait, 20, and the servo bridge, 12):
a short burst per frame on the path from camera to joints."""
PENDING_MAX = 4
"""Landmarks waiting for their depth frame (depth normally arrives first)."""


class PoseService(Service):
    """Subscribes landmarks, depth and camera info; publishes ``keys.HAND_POSE`` per landmarks."""

    name = "pose"
    rate_hz = None
    live_settings: ClassVar[tuple[str, ...]] = ("method",)

    def __init__(self, bus: Bus, settings: PoseSettings | None = None) -> None:
        super().__init__(bus)
        self.settings = settings or PoseSettings()
        self.estimator: PoseEstimator = create_estimator(
            self.settings.method, palm_length_m=self.settings.palm_length_m
        )
        self.landmarks = bus.events(keys.LANDMARKS, maxlen=32)
        self.depth_in = bus.events(keys.DEPTH, maxlen=32)
        self.info_in = bus.latest(keys.CAMERA_INFO, wake=False)
        self.info: CameraInfo | None = None
        self.depth: OrderedDict[int, DepthFrame] = OrderedDict()
        self.pending: list[HandLandmarks] = []
        self.last_hand_ns = 0
        self.no_info_drops = 0

    def apply_settings(self, new: HyperpalmSettings) -> None:
        """A new method starts a fresh estimator (its filters start over, like a lost hand)."""
        assert isinstance(new, PoseSettings)
        if new.method != self.settings.method:
            self.estimator = create_estimator(new.method)
        self.settings = new

    def tick(self, now_ns: int) -> None:
        info = self.info_in.take()
        if info is not None:
            self.info = info
        for d in self.depth_in.drain():
            self.depth[d.frame_seq] = d
            self.depth.move_to_end(d.frame_seq)
            while len(self.depth) > self.settings.depth_buffer:
                self.depth.popitem(last=False)
        self.pending.extend(self.landmarks.drain())
        waiting: list[HandLandmarks] = []
        newest_depth = max(self.depth, default=-1)
        for lm in self.pending:
            needs_depth = self.info is not None and self.info.has_depth and lm.detected
            if needs_depth and lm.frame_seq not in self.depth and lm.frame_seq > newest_depth:
                waiting.append(lm)  # its depth frame is probably still on the way
                continue
            self.process(lm, self.depth.get(lm.frame_seq) if needs_depth else None, now_ns)
        self.pending = waiting[-PENDING_MAX:]
        for lm in waiting[:-PENDING_MAX]:
            self.process(lm, None, now_ns)

    def process(self, lm: HandLandmarks, depth: DepthFrame | None, now_ns: int) -> None:
        """Estimate and publish one frame's pose; ``depth`` is that frame's depth or None."""
        started = time.perf_counter()
        origin = lm.header.origin_stamp_ns
        stamp_ns = origin or now_ns
        if not lm.detected or lm.points_px is None or self.info is None:
            self.no_info_drops += int(self.info is None and lm.detected)
            self.estimator.reset()
            self.publish(lm, None, started)
            return
        if stamp_ns - self.last_hand_ns > self.settings.lost_after_s * 1e9:
            self.estimator.reset()
        self.last_hand_ns = stamp_ns
        k = self.intrinsics(lm)
        uv = np.asarray(lm.points_px, dtype=np.float64)[:, :2]
        world = np.asarray(lm.world_m, dtype=np.float64) if lm.world_m is not None else None
        depth_m = None
        if depth is not None and depth.depth.shape == (k.height, k.width):
            uv, depth_m, k = crop_to_hand(uv, depth.depth, depth.depth_scale_m, k)
        try:
            result = self.estimator.estimate(uv, depth_m, k, world_m=world, stamp_s=stamp_ns / 1e9)
        except (
            ValueError,
            np.linalg.LinAlgError,
        ) as exc:  # degenerate geometry: no pose this frame
            log.debug("pose failed on frame %d: %s", lm.frame_seq, exc)
            result = None
        self.publish(lm, result, started)

    def intrinsics(self, lm: HandLandmarks) -> Intrinsics:
        """Camera intrinsics scaled to the landmarks' image size."""
        assert self.info is not None
        return Intrinsics.from_info(self.info).scaled_to(lm.image_width, lm.image_height)

    def publish(self, lm: HandLandmarks, result: PoseResult | None, started: float) -> None:
        ms = 1000 * (time.perf_counter() - started)
        header = self.header(lm.header.origin_stamp_ns)
        method = self.estimator.method
        pose = None
        if result is not None and np.all(np.abs(result.position_m) < 10.0):
            try:
                pose = HandPose(
                    header=header,
                    frame_seq=lm.frame_seq,
                    valid=True,
                    position_m=tuple(float(v) for v in result.position_m),
                    quaternion_wxyz=tuple(float(v) for v in result.quaternion_wxyz),
                    euler_deg=tuple(float(v) for v in result.euler_deg),
                    quality=float(np.clip(result.quality, 0.0, 1.0)),
                    has_depth=result.has_depth,
                    method=method,
                    processing_ms=ms,
                    track=result.track,
                    note=result.note[:80],
                )
            except ValueError as exc:  # NaN or out of range: say "no pose" rather than guess
                log.debug("pose rejected on frame %d: %s", lm.frame_seq, exc)
        if pose is None:
            pose = HandPose(
                header=header, frame_seq=lm.frame_seq, valid=False, method=method, processing_ms=ms
            )
        self.bus.publish(keys.HAND_POSE, pose)

    def health(self) -> tuple[HealthStatus, str]:
        if self.info is None:
            return HealthStatus.DEGRADED, "no camera info yet: cannot place the hand"
        if not self.info.has_depth:
            return HealthStatus.DEGRADED, (
                "no depth stream: poses from landmarks and hand size (modes drives them in its "
                "no-depth mode)"
            )
        return HealthStatus.OK, ""


def main() -> None:
    run_service(lambda bus: PoseService(bus, PoseSettings()), realtime_priority=REALTIME_PRIORITY)
