"""Pairing gesture and pose of the same camera frame, and judging whether a frame may drive."""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

from hyperpalm_modes.settings import ModesSettings
from hyperpalm_modes.state_machine import Trigger
from hyperpalm_schemas import Gesture, GestureLabel, HandPose, Message


@dataclass(frozen=True)
class Frame:
    """One camera frame's gesture and, when it came, its pose (same frame_seq)."""

    gesture: Gesture
    pose: HandPose | None

    @property
    def origin_stamp_ns(self) -> int:
        src = self.pose if self.pose is not None else self.gesture
        return src.header.origin_stamp_ns


class Pairer:
    """Joins gestures and poses by frame_seq, in arrival order.

    A gesture waits up to ``wait_s`` for its pose, except Close and no-hand frames, which
    need none and must act at once. A later complete frame releases earlier waiting ones.
    """

    def __init__(self, wait_s: float, keep_s: float, max_pending: int = 32) -> None:
        self.wait_ns = int(wait_s * 1e9)
        self.keep_ns = int(keep_s * 1e9)
        self.max_pending = max_pending
        self._gestures: OrderedDict[int, Gesture] = OrderedDict()
        self._poses: OrderedDict[int, HandPose] = OrderedDict()
        self.unpaired = 0

    def add_gesture(self, g: Gesture) -> None:
        self._gestures.pop(g.frame_seq, None)  # a restarted camera may reuse a seq
        self._gestures[g.frame_seq] = g
        while len(self._gestures) > self.max_pending:
            self._gestures.popitem(last=False)

    def add_pose(self, p: HandPose) -> None:
        self._poses.pop(p.frame_seq, None)
        self._poses[p.frame_seq] = p
        while len(self._poses) > self.max_pending:
            self._poses.popitem(last=False)
            self.unpaired += 1

    def _complete(self, g: Gesture, now_ns: int) -> bool:
        return (
            g.frame_seq in self._poses
            or g.label is GestureLabel.CLOSE
            or not g.hand_present
            or now_ns - g.header.stamp_ns >= self.wait_ns
        )

    def ready(self, now_ns: int) -> list[Frame]:
        """Frames that are complete (or waited long enough), oldest first."""
        items = list(self._gestures.values())
        last = max((i for i, g in enumerate(items) if self._complete(g, now_ns)), default=-1)
        out = []
        for g in items[: last + 1]:
            del self._gestures[g.frame_seq]
            out.append(Frame(g, self._poses.pop(g.frame_seq, None)))
        # A pose whose gesture never came is useless once older than keep_s.
        for seq, p in list(self._poses.items()):
            if now_ns - p.header.stamp_ns > self.keep_ns:
                del self._poses[seq]
                self.unpaired += 1
        return out


def too_old(msg: Message, now_ns: int, s: ModesSettings) -> bool:
    """Too old by its own stamp or its camera frame's (or stamped in the future)."""
    h = msg.header
    age = now_ns - h.stamp_ns
    if age > s.max_age_s * 1e9 or age < -s.max_age_s * 1e9:
        return True
    return h.origin_stamp_ns > 0 and now_ns - h.origin_stamp_ns > s.max_origin_age_s * 1e9


def problem(frame: Frame, now_ns: int, s: ModesSettings) -> Trigger | None:
    """Why this frame cannot drive motion, or None if it can."""
    g, p = frame.gesture, frame.pose
    if too_old(g, now_ns, s) or (p is not None and too_old(p, now_ns, s)):
        return Trigger.STALE
    if not g.hand_present or p is None or not p.valid:
        return Trigger.HAND_LOST
    if p.quality < s.min_quality:
        return Trigger.LOW_QUALITY
    if g.label is not GestureLabel.OPEN:
        return Trigger.GESTURE_NONE
    return None
