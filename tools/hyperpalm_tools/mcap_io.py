"""Record every key into MCAP and replay it: lossless channels plus Foxglove-readable JSON.

Each key gets a lossless channel (``hyperpalm-msgpack``: the payload exactly as sent) whose
schema is the message's JSON schema. Small messages also get a JSON channel (``<key>/json``)
so the recording opens in Foxglove; frames are left out of JSON to keep recording cheap.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from mcap.reader import make_reader
from mcap.writer import Writer

from hyperpalm_runtime.bus import key_matches
from hyperpalm_schemas import MESSAGE_TYPES, DecodeError, decode, peek_type

LOSSLESS = "hyperpalm-msgpack"
JSON_SKIP = {"ColorFrame", "DepthFrame"}


@dataclass(frozen=True)
class Recorded:
    """One message read back from a recording."""

    key: str
    log_time_ns: int
    payload: bytes


class McapRecorder:
    """Thread-safe MCAP writer fed with raw (key, payload) pairs from a subscriber callback."""

    def __init__(self, stream: IO[bytes], json_channels: bool = True) -> None:
        self._writer = Writer(stream)
        self._writer.start(profile="", library="hyperpalm")
        self._lock = threading.Lock()
        self._channels: dict[tuple[str, str], int] = {}
        self._schemas: dict[str, int] = {}
        self._json = json_channels
        self.count = 0
        self.undecodable = 0

    def _schema(self, type_name: str) -> int:
        if type_name not in self._schemas:
            model = MESSAGE_TYPES.get(type_name)
            data = json.dumps(model.model_json_schema() if model else {}).encode()
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding="jsonschema", data=data
            )
        return self._schemas[type_name]

    def _channel(self, topic: str, type_name: str, encoding: str) -> int:
        ident = (topic, encoding)
        if ident not in self._channels:
            self._channels[ident] = self._writer.register_channel(
                topic=topic, message_encoding=encoding, schema_id=self._schema(type_name)
            )
        return self._channels[ident]

    def write(self, key: str, payload: bytes, log_time_ns: int | None = None) -> None:
        t = log_time_ns if log_time_ns is not None else time.time_ns()
        try:
            type_name = peek_type(payload)
        except DecodeError:
            type_name, self.undecodable = "Unknown", self.undecodable + 1
        with self._lock:
            chan = self._channel(key, type_name, LOSSLESS)
            self._writer.add_message(chan, log_time=t, data=payload, publish_time=t)
            self.count += 1
            if self._json and type_name in MESSAGE_TYPES and type_name not in JSON_SKIP:
                try:
                    msg = decode(payload, MESSAGE_TYPES[type_name])
                except DecodeError:
                    return
                jchan = self._channel(key + "/json", type_name, "json")
                data = msg.model_dump_json().encode()
                self._writer.add_message(jchan, log_time=t, data=data, publish_time=t)

    def finish(self) -> None:
        with self._lock:
            self._writer.finish()


def read_recording(path: Path, key_filter: str | None = None) -> Iterator[Recorded]:
    """The lossless messages of a recording, in log-time order."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        for _schema, channel, message in reader.iter_messages(log_time_order=True):
            if channel.message_encoding != LOSSLESS:
                continue
            if key_filter and not key_matches(key_filter, channel.topic):
                continue
            yield Recorded(channel.topic, message.log_time, bytes(message.data))


def replay(
    messages: list[Recorded],
    put: Callable[[str, bytes], None],
    speed: float = 1.0,
    stop: threading.Event | None = None,
) -> int:
    """Send recorded messages with their original spacing divided by ``speed``; 0 = flat out."""
    if not messages:
        return 0
    t0 = messages[0].log_time_ns
    start = time.monotonic()
    sent = 0
    for m in messages:
        if stop is not None and stop.is_set():
            break
        if speed > 0:
            due = start + (m.log_time_ns - t0) / 1e9 / speed
            delay = due - time.monotonic()
            if delay > 0:
                if stop is not None:
                    if stop.wait(delay):
                        break
                else:
                    time.sleep(delay)
        put(m.key, m.payload)
        sent += 1
    return sent


def summarise(payload: bytes) -> dict[str, Any]:
    """A JSON-friendly view of a payload for ``hyperpalm echo`` (arrays shown by shape)."""
    type_name = peek_type(payload)
    model = MESSAGE_TYPES.get(type_name)
    if model is None:
        return {"type": type_name}
    msg = decode(payload, model)
    return {"type": type_name, **msg.model_dump(mode="json")}
