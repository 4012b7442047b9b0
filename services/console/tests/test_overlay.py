"""Hand frames go out with the landmarks of that very frame."""

from __future__ import annotations

from hyperpalm_console.overlay import OverlayPairer
from hyperpalm_console.service import ConsoleService
from hyperpalm_console.settings import ConsoleSettings
from hyperpalm_console.testing import frame_messages, header
from hyperpalm_runtime import MemoryBus
from hyperpalm_schemas import HandLandmarks, keys

MS = 1_000_000
T0 = 1_700_000_000 * 10**9  # a fixed past instant: the bus drops messages stamped ahead of now


def landmarks(seq: int) -> HandLandmarks:
    """Landmarks of frame ``seq``, captured at 20 fps from T0."""
    cap = T0 + seq * 50 * MS
    return HandLandmarks(header=header("gesture", seq, cap + 30 * MS, cap), frame_seq=seq,
                         image_width=640, image_height=480, detected=False)  # fmt: skip


def cap(seq: int) -> int:
    return T0 + seq * 50 * MS


def test_a_frame_waits_for_its_own_landmarks() -> None:
    p = OverlayPairer(wait_ns=150 * MS)
    p.add_landmarks(landmarks(4))
    assert p.add_frame(5, cap(5), b"jpeg5", {"seq": 5}, T0) == []
    assert p.poll(T0 + 10 * MS) == []
    p.add_landmarks(landmarks(5))
    [(meta, jpeg)] = p.poll(T0 + 20 * MS)
    assert jpeg == b"jpeg5" and meta["overlay"]["frame_seq"] == 5 and meta["overlay"]["exact"]


def test_a_skipped_frame_goes_out_with_the_nearest_landmarks() -> None:
    p = OverlayPairer(wait_ns=150 * MS)
    assert p.add_frame(5, cap(5), b"j", {"seq": 5}, T0) == []
    p.add_landmarks(landmarks(6))  # the gesture service answered a later frame: 5 is skipped
    [(meta, _)] = p.poll(T0 + MS)
    assert meta["overlay"]["frame_seq"] == 6 and meta["overlay"]["exact"] is False


def test_without_landmarks_a_frame_waits_no_longer_than_the_limit() -> None:
    p = OverlayPairer(wait_ns=150 * MS)
    assert p.add_frame(5, cap(5), b"j", {"seq": 5}, T0) == []
    assert p.poll(T0 + 149 * MS) == []
    [(meta, _)] = p.poll(T0 + 150 * MS)
    assert meta["overlay"] is None


def test_a_newer_frame_releases_the_held_one() -> None:
    p = OverlayPairer(wait_ns=150 * MS)
    p.add_frame(5, cap(5), b"j5", {"seq": 5}, T0)
    [(meta, jpeg)] = p.add_frame(6, cap(6), b"j6", {"seq": 6}, T0 + 80 * MS)
    assert jpeg == b"j5" and meta["overlay"] is None


def test_service_sends_the_hand_frame_once_its_landmarks_are_in() -> None:
    bus = MemoryBus()
    svc = ConsoleService(bus, ConsoleSettings(), serve=False)
    stages = {topic.name: (topic, msg) for topic, msg, _ in frame_messages(3, T0)}
    bus.publish(*stages[keys.COLOR.name])
    svc.tick(T0 + 5 * MS)
    assert "hand" not in svc.last_frames  # held: its landmarks are not in yet
    bus.publish(*stages[keys.LANDMARKS.name])
    svc.tick(T0 + 25 * MS)
    assert "hand" in svc.last_frames and svc.frame_info["hand"]["seq"] == 3
    assert svc.pairer.exact == 1


def test_landmarks_captured_too_far_away_are_not_drawn() -> None:
    p = OverlayPairer(wait_ns=150 * MS, near_ns=500 * MS)
    p.add_landmarks(landmarks(1))  # captured 450 ms before frame 10: near enough
    [(meta, _)] = p.add_frame(10, cap(10), b"j", {}, T0) + p.poll(T0 + 150 * MS)
    assert meta["overlay"]["frame_seq"] == 1 and not meta["overlay"]["exact"]
    p = OverlayPairer(wait_ns=150 * MS, near_ns=500 * MS)
    p.add_landmarks(landmarks(1))  # 550 ms before frame 12: too old to sit on this picture
    [(meta, _)] = p.add_frame(12, cap(12), b"j", {}, T0) + p.poll(T0 + 150 * MS)
    assert meta["overlay"] is None
