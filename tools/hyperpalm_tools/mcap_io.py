"""Record keys into MCAP and replay them: compact channels that replay, plus Foxglove's own.

Each key gets one channel that replays (its schema is the message's JSON schema):

* ``hyperpalm-msgpack``: the payload exactly as sent, or, for a raw colour frame, the same
  frame re-encoded as JPEG (channel metadata ``recoded: jpeg``; every consumer reads both);
* ``hyperpalm-depth16``: depth, the payload exactly as sent, compressed losslessly by
  ``depth_codec`` (row differences, byte planes, zstd), kept at most ``depth_hz`` times a
  second; ``hyperpalm-msgpack+zstd`` (the payload zstd-compressed) is still read.

``--raw`` keeps every payload as sent. Small messages also get a JSON channel
(``<key>/json``) for plots, and the Foxglove channels of ``foxglove_view`` give pictures:
camera images, depth, the transform tree, the hand skeleton and the robot's URDF.
"""

from __future__ import annotations

import contextlib
import json
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
import zstandard
from mcap.reader import make_reader
from mcap.writer import Writer

from hyperpalm_runtime.bus import key_matches
from hyperpalm_schemas import (
    MESSAGE_TYPES,
    ColorFrame,
    DecodeError,
    DepthFrame,
    Message,
    decode,
    encode,
    peek_stamp,
    peek_type,
    restamp,
)
from hyperpalm_tools import depth_codec, foxglove_view
from hyperpalm_tools.foxglove_view import FoxgloveView, jpeg_of

LOSSLESS = "hyperpalm-msgpack"
ZSTD = "hyperpalm-msgpack+zstd"
DEPTH16 = "hyperpalm-depth16"
REPLAYABLE = (LOSSLESS, ZSTD, DEPTH16)
JSON_SKIP = {"ColorFrame", "DepthFrame"}
JSON_DIGITS = 6
"""Significant digits of the floats in the JSON channels (plots and Foxglove's): a float's
17 digits are mostly noise to a plot and halve what chunk compression can do; ints (stamps)
are kept whole."""


@dataclass(frozen=True)
class Recorded:
    """One message read back from a recording."""

    key: str
    log_time_ns: int
    payload: bytes


@dataclass(frozen=True)
class RecordOptions:
    """How a recording is written."""

    raw: bool = False
    """Keep every payload exactly as sent (large: raw colour and depth)."""
    jpeg_quality: int = 50
    """Of raw colour frames (Huffman tables optimised: ~20 % smaller at the same pixels)."""
    depth_hz: float = 0.5
    """Depth frames kept per second and key (0: all); each costs 35-190 kB even compressed
    losslessly (sensor noise does not compress), so all 30 a second would be 60-350 MB a
    minute."""
    json_channels: bool = True
    foxglove: bool = True
    preview_hz: float = 5.0
    """Rate of the Foxglove image, depth and hand skeleton previews."""
    preview_width: int = 320
    """Foxglove camera previews are scaled down to this width (0: as recorded); the
    replayable channels keep every frame at full size."""
    plot_hz: float = 20.0
    """Rate of the JSON plot channels and the transforms, per key."""
    robot: str = "hp1"


class McapRecorder:
    """Thread-safe MCAP writer fed with raw (key, payload) pairs from a subscriber callback."""

    def __init__(self, stream: IO[bytes], options: RecordOptions | None = None) -> None:
        self.options = options or RecordOptions()
        self._writer = Writer(stream)
        self._writer.start(profile="", library="hyperpalm")
        self._lock = threading.Lock()
        self._channels: dict[tuple[str, str], int] = {}
        self._schemas: dict[str, int] = {}
        self._zstd = zstandard.ZstdCompressor(level=3)
        self._depth_last: dict[str, int] = {}
        self._view = FoxgloveView(
            self.options.robot,
            self.options.preview_hz,
            self.options.plot_hz,
            preview_width=self.options.preview_width,
        )
        self._plot_last: dict[str, int] = {}
        self._open = True
        self.count = 0
        self.undecodable = 0
        self.first_ns: int | None = None
        self.last_ns = 0

    def _schema(self, type_name: str) -> int:
        if type_name not in self._schemas:
            if type_name.startswith("foxglove."):
                data = foxglove_view.schema(type_name.removeprefix("foxglove."))
            elif type_name == "std_msgs/String":
                data = foxglove_view.DESCRIPTION_SCHEMA
            else:
                model = MESSAGE_TYPES.get(type_name)
                data = model.model_json_schema() if model else {}
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding="jsonschema", data=json.dumps(data).encode()
            )
        return self._schemas[type_name]

    def _channel(
        self, topic: str, type_name: str, encoding: str, meta: dict[str, str] | None = None
    ) -> int:
        ident = (topic, encoding)
        if ident not in self._channels:
            self._channels[ident] = self._writer.register_channel(
                topic=topic,
                message_encoding=encoding,
                schema_id=self._schema(type_name),
                metadata=meta or {},
            )
        return self._channels[ident]

    def _add(self, chan: int, t: int, data: bytes) -> None:
        self._writer.add_message(chan, log_time=t, data=data, publish_time=t)

    def write(self, key: str, payload: bytes, log_time_ns: int | None = None) -> None:
        t = log_time_ns if log_time_ns is not None else time.time_ns()
        try:
            type_name = peek_type(payload)
        except DecodeError:
            type_name = "Unknown"
        model = MESSAGE_TYPES.get(type_name)
        msg = _decoded(payload, model) if model is not None else None
        if model is None:
            type_name = "Unknown"
        o = self.options
        if type_name == "DepthFrame" and not o.raw and o.depth_hz > 0:
            if t - self._depth_last.get(key, -(1 << 62)) < 1e9 / o.depth_hz:
                return
            self._depth_last[key] = t
        stored, encoding, meta, jpeg = payload, LOSSLESS, None, None
        if not o.raw and isinstance(msg, ColorFrame):
            jpeg = jpeg_of(msg, o.jpeg_quality)
            if msg.encoding == "bgr8":
                recoded = ColorFrame(
                    header=msg.header,
                    camera=msg.camera,
                    encoding="jpeg",
                    width=msg.width,
                    height=msg.height,
                    jpeg=np.frombuffer(jpeg, dtype=np.uint8),
                )
                stored, meta = encode(recoded), {"recoded": "jpeg"}
        with self._lock:
            if not self._open:
                return
            if not o.raw and isinstance(msg, DepthFrame):  # a compressor is not thread-safe
                stored, encoding = self._depth(payload, msg)
            fox: list[foxglove_view.Out] = []
            if o.foxglove and msg is not None and self._view.wants(key):
                if not self._view.description_sent:
                    fox.append(self._view.description())
                fox += self._view.add(key, msg, t, jpeg)
            self._add(self._channel(key, type_name, encoding, meta), t, stored)
            self.count += 1
            self.undecodable += msg is None
            self.first_ns = t if self.first_ns is None else min(self.first_ns, t)
            self.last_ns = max(self.last_ns, t)
            if (
                o.json_channels
                and msg is not None
                and type_name not in JSON_SKIP
                and self._plot(key, t)
            ):
                jchan = self._channel(key + "/json", type_name, "json")
                self._add(jchan, t, plot_json(msg.model_dump(mode="json")))
            for topic, schema_name, body in fox:
                self._add(self._channel(topic, schema_name, "json"), t, plot_json(body))

    def _depth(self, payload: bytes, msg: DepthFrame) -> tuple[bytes, str]:
        try:
            return depth_codec.pack(payload, msg.height, msg.width, self._zstd), DEPTH16
        except depth_codec.DepthCodecError:
            return self._zstd.compress(payload), ZSTD

    def _plot(self, key: str, t: int) -> bool:
        if (
            self.options.plot_hz <= 0
            or t - self._plot_last.get(key, -(1 << 62)) >= 1e9 / self.options.plot_hz
        ):
            self._plot_last[key] = t
            return True
        return False

    def finish(self) -> None:
        with self._lock:
            if self._open:
                self._open = False
                self._writer.finish()


def _rounded(value: Any) -> Any:
    if type(value) is float:
        return float(f"{value:.{JSON_DIGITS}g}")
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    return value


def plot_json(body: Any) -> bytes:
    """Compact JSON with floats to ``JSON_DIGITS`` significant digits."""
    return json.dumps(_rounded(body), separators=(",", ":")).encode()


def _decoded(payload: bytes, model: type[Message]) -> Message | None:
    try:
        return decode(payload, model)
    except DecodeError:
        return None


@dataclass(frozen=True)
class Selection:
    """Which messages of a recording to read: keys (any of), not these, and a time window."""

    keys: Sequence[str] = ()
    exclude: Sequence[str] = ()
    start_s: float = 0.0
    """From this many seconds after the recording's first message."""
    end_s: float | None = None

    def takes(self, topic: str) -> bool:
        if self.keys and not any(key_matches(k, topic) for k in self.keys):
            return False
        return not any(key_matches(k, topic) for k in self.exclude)


def _payload(encoding: str, data: bytes, unzstd: zstandard.ZstdDecompressor) -> bytes:
    if encoding == DEPTH16:
        return depth_codec.unpack(bytes(data), unzstd)
    return unzstd.decompress(data) if encoding == ZSTD else bytes(data)


def read_recording(
    path: Path, key_filter: str | None = None, selection: Selection | None = None
) -> Iterator[Recorded]:
    """The replayable messages of a recording in log-time order, read chunk by chunk (memory
    stays flat whatever the file's length)."""
    sel = selection or Selection(keys=(key_filter,) if key_filter else ())
    unzstd = zstandard.ZstdDecompressor()
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = None
        start = end = None
        if summary is not None:
            topics = [
                c.topic
                for c in summary.channels.values()
                if c.message_encoding in REPLAYABLE and sel.takes(c.topic)
            ]
            if not topics:
                return
            first = summary.statistics.message_start_time if summary.statistics else 0
            start = first + int(sel.start_s * 1e9) if sel.start_s else None
            end = first + int(sel.end_s * 1e9) if sel.end_s is not None else None
        messages = reader.iter_messages(
            topics=topics, starting_at=start, ending_before=end, log_time_order=True
        )
        for _schema, channel, message in messages:
            if channel.message_encoding not in REPLAYABLE or not sel.takes(channel.topic):
                continue
            data = _payload(channel.message_encoding, message.data, unzstd)
            yield Recorded(channel.topic, message.log_time, data)


def live(payload: bytes, stamp_ns: int) -> bytes:
    """The payload stamped ``stamp_ns``, origin moved as much (unchanged if it has no header)."""
    try:
        return restamp(payload, stamp_ns)
    except DecodeError:
        return payload


@dataclass
class Replayed:
    """What a replay pass sent."""

    sent: int = 0
    shift_ns: int = 0
    """How far the first message's stamps moved."""


def replay(
    messages: Iterable[Recorded],
    put: Callable[[str, bytes], None],
    speed: float = 1.0,
    stop: threading.Event | None = None,
    retime: bool = True,
    clock: Callable[[], int] = time.time_ns,
) -> Replayed:
    """Send recorded messages with their original spacing divided by ``speed`` (0: flat out).

    ``retime``: each message is stamped when it is sent, its origin (camera capture) stamp
    moved by as much, so replayed traffic looks live with the latencies it had when recorded
    (the recorder's own delay, log time minus stamp, is not replayed); otherwise the recorded
    stamps are sent, and live services reject them as stale.
    """
    t0: int | None = None
    start = time.monotonic()
    wall0 = 0
    done = Replayed()
    for m in messages:
        if stop is not None and stop.is_set():
            break
        if t0 is None:
            t0, start, wall0 = m.log_time_ns, time.monotonic(), clock()
        offset_s = (m.log_time_ns - t0) / 1e9 / speed if speed > 0 else None
        if offset_s is not None:
            delay = start + offset_s - time.monotonic()
            if delay > 0:
                if stop is not None:
                    if stop.wait(delay):
                        break
                else:
                    time.sleep(delay)
        payload = m.payload
        if retime:
            due = wall0 + int(offset_s * 1e9) if offset_s is not None else clock()
            payload = live(m.payload, due)
            if done.sent == 0:
                with contextlib.suppress(DecodeError):
                    done.shift_ns = due - peek_stamp(m.payload)
        put(m.key, payload)
        done.sent += 1
    return done


def keys_in(path: Path, selection: Selection | None = None) -> set[str]:
    """The replayable keys of a recording (from its summary; empty if it has none)."""
    sel = selection or Selection()
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    if summary is None:
        return set()
    return {
        c.topic
        for c in summary.channels.values()
        if c.message_encoding in REPLAYABLE and sel.takes(c.topic)
    }


def summarise(payload: bytes) -> dict[str, Any]:
    """A JSON-friendly view of a payload for ``hyperpalm echo`` (arrays shown by shape)."""
    type_name = peek_type(payload)
    model = MESSAGE_TYPES.get(type_name)
    if model is None:
        return {"type": type_name}
    msg = decode(payload, model)
    return {"type": type_name, **msg.model_dump(mode="json")}
