"""MCAP record and replay: storage, selection and re-timing in-process, and through the CLI
over real Zenoh on loopback."""

from __future__ import annotations

import itertools
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from hyperpalm_runtime.testing import loopback_router, peer_env, peer_settings, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import (
    MESSAGE_TYPES,
    ColorFrame,
    DepthFrame,
    Header,
    decode,
    encode,
    peek_type,
)
from hyperpalm_schemas.samples import topic_examples
from hyperpalm_tools.mcap_io import (
    McapRecorder,
    Recorded,
    RecordOptions,
    Selection,
    read_recording,
    replay,
)


def _fake_keys() -> list[tuple[str, bytes]]:
    out = []
    for topic, msg in topic_examples():
        out.append((topic.key("hp1", **{p: "sample" for p in topic.params}), encode(msg)))
    return out


def _write(
    path: Path, sent: list[tuple[str, bytes]], options: RecordOptions, step: int = 1
) -> None:
    with open(path, "wb") as f:
        rec = McapRecorder(f, options)
        for i, (key, payload) in enumerate(sent):
            rec.write(key, payload, log_time_ns=1_000_000_000 + i * step)
        rec.finish()


def _smooth_frame(seq: int) -> ColorFrame:
    y, x = np.mgrid[0:120, 0:160]
    image = np.stack([x, y, (x + y) // 2], axis=-1).astype(np.uint8)
    h = Header(source="camera", seq=seq, stamp_ns=5_000 + seq, origin_stamp_ns=5_000 + seq)
    return ColorFrame(header=h, camera="demo", encoding="bgr8", width=160, height=120, image=image)


def test_raw_recording_replays_to_identical_messages(tmp_path: Path) -> None:
    path = tmp_path / "session.mcap"
    sent = _fake_keys()
    _write(path, sent, RecordOptions(raw=True))
    assert [(m.key, m.payload) for m in read_recording(path)] == sent


def test_default_recording_keeps_all_but_colour_exact_and_colour_as_jpeg(tmp_path: Path) -> None:
    path = tmp_path / "session.mcap"
    frame = _smooth_frame(7)
    sent = [*_fake_keys(), ("hyperpalm/hp1/camera/color", encode(frame))]
    _write(path, sent, RecordOptions())
    back = list(read_recording(path))
    assert [m.key for m in back] == [k for k, _ in sent]
    for (_key, payload), m in zip(sent, back, strict=True):
        original = decode(payload, MESSAGE_TYPES[peek_type(payload)])
        if isinstance(original, ColorFrame) and original.encoding == "bgr8":
            got = decode(m.payload, ColorFrame)
            assert got.encoding == "jpeg" and got.header == original.header
            assert (got.width, got.height) == (original.width, original.height)
        else:  # depth is zstd-compressed, byte for byte
            assert m.payload == payload, type(original).__name__
    import cv2

    got = decode(back[-1].payload, ColorFrame)
    assert got.jpeg is not None
    pixels = cv2.imdecode(np.frombuffer(bytes(got.jpeg), np.uint8), cv2.IMREAD_COLOR)
    assert frame.image is not None and pixels is not None
    assert np.abs(pixels.astype(int) - frame.image.astype(int)).mean() < 3.0


def test_default_recording_is_much_smaller_than_raw(tmp_path: Path) -> None:
    frames = [("hyperpalm/hp1/camera/color", encode(_smooth_frame(i))) for i in range(30)]
    _write(tmp_path / "raw.mcap", frames, RecordOptions(raw=True, foxglove=False), 33_000_000)
    _write(tmp_path / "small.mcap", frames, RecordOptions(foxglove=False), 33_000_000)
    raw, small = (tmp_path / "raw.mcap").stat().st_size, (tmp_path / "small.mcap").stat().st_size
    print(f"30 frames 160x120: raw {raw} B, JPEG {small} B")
    assert small < raw / 4


def test_depth_is_kept_at_depth_hz(tmp_path: Path) -> None:
    depth = next(m for _t, m in topic_examples() if isinstance(m, DepthFrame))
    sent = [("hyperpalm/hp1/camera/depth", encode(depth))] * 30  # 30 Hz for one second
    path = tmp_path / "d.mcap"
    _write(path, sent, RecordOptions(depth_hz=5.0), step=33_333_333)
    assert len(list(read_recording(path))) == 5
    _write(path, sent, RecordOptions(depth_hz=0.0), step=33_333_333)
    assert len(list(read_recording(path))) == 30


def test_selection_by_keys_exclude_and_window(tmp_path: Path) -> None:
    path = tmp_path / "s.mcap"
    sent = _fake_keys()
    _write(path, sent, RecordOptions(raw=True), step=100_000_000)  # 0.1 s apart

    def keys(sel: Selection) -> list[str]:
        return [m.key for m in read_recording(path, selection=sel)]

    every = [k for k, _ in sent]
    assert keys(Selection()) == every
    wanted = ("hyperpalm/hp1/hand/*", "hyperpalm/hp1/robot/**")
    assert keys(Selection(keys=wanted)) == [k for k in every if "/hand/" in k or "/robot/" in k]
    assert keys(Selection(exclude=("hyperpalm/hp1/camera/**",))) == [
        k for k in every if not k.startswith("hyperpalm/hp1/camera/")
    ]
    assert keys(Selection(start_s=0.25, end_s=0.55)) == every[3:6]


def test_replay_retimes_stamps_together_and_keeps_spacing() -> None:
    frames = [
        Recorded("hyperpalm/hp1/camera/color", 1_000_000_000 + i * 50_000_000, encode(f))
        for i, f in enumerate(_smooth_frame(s) for s in range(4))
    ]
    got: list[ColorFrame] = []
    now = 9_000_000_000_000_000_000
    done = replay(frames, lambda _k, p: got.append(decode(p, ColorFrame)), speed=20.0,
                  clock=lambda: now)  # fmt: skip
    assert (
        done.sent == 4
        and done.shift_ns == now - decode(frames[0].payload, ColorFrame).header.stamp_ns
    )
    for original, m in zip(frames, got, strict=True):
        before = decode(original.payload, ColorFrame).header
        # at 20x, each message is stamped when it is due: 1/20 of its recorded offset on
        offset = original.log_time_ns - frames[0].log_time_ns
        assert m.header.stamp_ns == now + offset // 20
        # stamp and origin moved together: the latency is kept
        assert (
            m.header.stamp_ns - m.header.origin_stamp_ns == before.stamp_ns - before.origin_stamp_ns
        )
        assert m.header.seq == before.seq
    kept: list[bytes] = []
    replay(frames, lambda _k, p: kept.append(p), speed=0.0, retime=False)
    assert kept == [f.payload for f in frames]


def test_replay_at_speed_one_stamps_each_message_when_it_is_sent() -> None:
    frames = [
        Recorded("k", 1_000_000_000 + i * 20_000_000, encode(_smooth_frame(s)))
        for i, s in enumerate(range(5))
    ]
    got: list[tuple[int, ColorFrame]] = []
    replay(frames, lambda _k, p: got.append((time.time_ns(), decode(p, ColorFrame))), speed=1.0)
    for original, (sent_ns, m) in zip(frames, got, strict=True):
        before = decode(original.payload, ColorFrame).header
        assert 0 <= sent_ns - m.header.stamp_ns < 1_000_000_000  # looks just sent
        assert (
            m.header.stamp_ns - m.header.origin_stamp_ns == before.stamp_ns - before.origin_stamp_ns
        )
    spacing = [b.header.stamp_ns - a.header.stamp_ns for (_, a), (_, b) in itertools.pairwise(got)]
    assert all(s >= 20_000_000 for s in spacing)  # never closer than recorded
    assert np.array_equal(np.asarray(got[0][1].image), np.asarray(_smooth_frame(0).image))


def test_reading_streams_in_flat_memory(tmp_path: Path) -> None:
    import tracemalloc

    path = tmp_path / "big.mcap"
    frame = encode(_smooth_frame(1))
    big = [("hyperpalm/hp1/camera/color", frame)] * 1500  # 86 MB of raw frames
    _write(path, big, RecordOptions(raw=True, foxglove=False), 33_000_000)
    tracemalloc.start()
    n = total = 0
    for m in read_recording(path):
        n, total = n + 1, total + len(m.payload)
    _current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(f"read {n} messages of {len(frame)} B ({path.stat().st_size / 1e6:.0f} MB file) "
          f"with a peak of {peak / 1e6:.1f} MB")  # fmt: skip
    assert n == 1500
    assert peak < 0.05 * total


@pytest.mark.integration
def test_cli_record_then_replay_over_zenoh(tmp_path: Path) -> None:
    path = tmp_path / "cli.mcap"
    with loopback_router() as endpoint:
        env = peer_env(endpoint)
        recorder = subprocess.Popen(
            [sys.executable, "-m", "hyperpalm_tools", "record", str(path), "--duration", "15",
             "--raw"],
            env=env,
            stderr=subprocess.PIPE,
            text=True,
        )  # fmt: skip
        bus = ZenohBus(peer_settings(endpoint))
        sent = _fake_keys()
        # Generous on a loaded machine: the recorder starts a Python and a Zenoh session first.
        assert wait_for(lambda: all(bus.has_subscribers(k) for k, _ in sent), timeout_s=60)
        for key, payload in sent:
            bus.put_raw(key, payload)
            time.sleep(0.01)
        _out, err = recorder.communicate(timeout=30)
        assert recorder.returncode == 0, err
        assert "MB per minute" in err
        recorded = list(read_recording(path))
        assert [(m.key, m.payload) for m in recorded] == sent

        got: list[tuple[str, bytes]] = []
        lock = threading.Lock()

        def on(k: str, p: bytes) -> None:
            with lock:
                got.append((k, p))

        bus.subscribe_raw("hyperpalm/hp1/**", on)
        time.sleep(1.0)

        def run_replay(*extra: str) -> None:
            replayer = subprocess.run(
                [sys.executable, "-m", "hyperpalm_tools", "replay", str(path), "--warmup", "2",
                 *extra],
                env=env,
                capture_output=True,
                text=True,
                timeout=60,
            )  # fmt: skip
            assert replayer.returncode == 0, replayer.stderr

        run_replay("--keep-stamps")
        assert wait_for(lambda: len(got) >= len(sent), timeout_s=10)
        assert sorted(got) == sorted(sent)
        with lock:
            got.clear()
        before = time.time_ns()
        run_replay("--exclude", "hyperpalm/hp1/camera/**", "hyperpalm/hp1/health/*")
        wanted = [
            (k, p)
            for k, p in sent
            if not k.startswith(("hyperpalm/hp1/camera/", "hyperpalm/hp1/health/"))
        ]
        assert wait_for(lambda: len(got) >= len(wanted), timeout_s=10)
        bus.close()
    assert sorted(k for k, _ in got) == sorted(k for k, _ in wanted)
    after = time.time_ns()
    logged = {m.key: m for m in recorded}
    for k, p in got:  # re-timed: stamped when replayed, latency to the capture kept
        new = decode(p, MESSAGE_TYPES[peek_type(p)]).header
        old = decode(logged[k].payload, MESSAGE_TYPES[peek_type(p)]).header
        assert before <= new.stamp_ns <= after
        if old.origin_stamp_ns:
            assert new.stamp_ns - new.origin_stamp_ns == old.stamp_ns - old.origin_stamp_ns
