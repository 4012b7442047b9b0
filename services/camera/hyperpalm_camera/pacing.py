"""Drop frames at the source when the hand landmarker cannot keep up.

The gesture service answers each colour frame it processes with landmarks carrying the
frame's ``seq``. A frame sent while the landmarker is still busy would wait behind it, and a
newer one arriving meanwhile would overwrite it there (latest-only): its encode and transport
spent for nothing, and the frame that does get processed is as old as the wait. So the camera
holds the newest capture while ``max_in_flight`` sent frames are unanswered, sends it when the
answer comes, and drops it (a newer capture replaces it, or it has waited ``max_wait_s``):
what reaches MediaPipe is at most ``max_wait_s`` old, however slow the machine.

Nothing here stalls the camera: a frame unanswered for ``answer_timeout_s`` counts as lost,
and with no answer heard for ``listen_window_s`` (no gesture service running, or it died) the
camera sends every frame at once.
"""

from __future__ import annotations

from collections import deque
from typing import Generic, TypeVar

T = TypeVar("T")


class SourcePacer(Generic[T]):
    """Which capture to send now, from the frames sent and the answers heard.

    Pure: times are passed in (seconds on one clock), sequence numbers rise."""

    def __init__(
        self,
        max_in_flight: int,
        max_wait_s: float,
        answer_timeout_s: float,
        listen_window_s: float,
    ) -> None:
        self.max_in_flight = max_in_flight
        self.max_wait_s = max_wait_s
        self.answer_timeout_s = answer_timeout_s
        self.listen_window_s = listen_window_s
        self.skipped = 0
        self._in_flight: deque[tuple[int, float]] = deque()  # (seq, sent at), oldest first
        self._answered_seq = -1
        self._answered_at: float | None = None
        self._held: tuple[T, float] | None = None

    def sent(self, seq: int, now_s: float) -> None:
        """A frame left with this ``seq``."""
        self._in_flight.append((seq, now_s))

    def answered(self, frame_seq: int, now_s: float) -> None:
        """Landmarks for the frame ``frame_seq`` arrived (it and every earlier one are done)."""
        self._answered_seq = max(self._answered_seq, frame_seq)
        self._answered_at = now_s

    def in_flight(self, now_s: float) -> int:
        """Frames sent, not answered, and not yet given up as lost."""
        q = self._in_flight
        while q and (q[0][0] <= self._answered_seq or now_s - q[0][1] > self.answer_timeout_s):
            q.popleft()
        return len(q)

    def paced(self, now_s: float) -> bool:
        """Whether a landmarker is answering, so that pacing applies."""
        return (
            self.max_in_flight > 0
            and self._answered_at is not None
            and now_s - self._answered_at <= self.listen_window_s
        )

    def hold(self, capture: T, now_s: float) -> None:
        """A new capture: it replaces one still held (that one is skipped)."""
        if self._held is not None:
            self.skipped += 1
        self._held = (capture, now_s)

    def release(self, now_s: float) -> T | None:
        """The held capture if it may go now (then call ``sent``); None while it waits, or
        once it has waited too long (skipped)."""
        if self._held is None:
            return None
        capture, held_at = self._held
        if not self.paced(now_s):
            self._held = None
            return capture
        if now_s - held_at > self.max_wait_s:
            self._held = None
            self.skipped += 1
            return None
        if self.in_flight(now_s) < self.max_in_flight:
            self._held = None
            return capture
        return None
