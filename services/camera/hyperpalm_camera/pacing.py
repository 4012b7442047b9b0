"""Drop frames at the source when the hand landmarker cannot keep up.

The gesture service answers each colour frame it processes with landmarks carrying the
frame's ``seq``. A frame sent while the landmarker is still busy with earlier ones would only
wait behind it (latest-only, it may be overwritten there too): the wait adds to its latency,
and the encode and transport are spent for nothing. So the camera sends a frame only while
fewer than ``max_in_flight`` sent frames are unanswered, and skips the capture otherwise; the
next capture, a frame interval later, is fresh.

Nothing here stalls the camera: a frame unanswered for ``answer_timeout_s`` counts as lost,
and with no answer heard for ``listen_window_s`` (no gesture service running, or it died) the
camera sends every frame.
"""

from __future__ import annotations

from collections import deque


class SourcePacer:
    """Whether to send the next capture, from the frames sent and the answers heard.

    Pure: times are passed in (seconds on any monotonic clock), sequence numbers rise."""

    def __init__(self, max_in_flight: int, answer_timeout_s: float, listen_window_s: float) -> None:
        self.max_in_flight = max_in_flight
        self.answer_timeout_s = answer_timeout_s
        self.listen_window_s = listen_window_s
        self.skipped = 0
        self._in_flight: deque[tuple[int, float]] = deque()  # (seq, sent at), oldest first
        self._answered_seq = -1
        self._answered_at: float | None = None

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

    def may_send(self, now_s: float) -> bool:
        """Send this capture (True), or skip it (False, counted in ``skipped``)."""
        busy = self.in_flight(now_s)
        if not self.paced(now_s) or busy < self.max_in_flight:
            return True
        self.skipped += 1
        return False
