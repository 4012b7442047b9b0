"""``hyperpalm foxglove``: the recording's Foxglove channels, live, over the Foxglove WebSocket
protocol (``foxglove-sdk``); open Foxglove and connect to ``ws://127.0.0.1:8765``."""

from __future__ import annotations

import json
import threading
import time

import foxglove

from hyperpalm_runtime.bus import Bus
from hyperpalm_schemas import MESSAGE_TYPES, DecodeError, decode, keys, peek_type
from hyperpalm_tools import foxglove_view
from hyperpalm_tools.foxglove_view import FoxgloveView


class LiveView:
    """Bus messages in, Foxglove channels out on a WebSocket server."""

    def __init__(self, bus: Bus, host: str, port: int, preview_hz: float) -> None:
        self._server = foxglove.start_server(name="hyperpalm", host=host, port=port)
        self._view = FoxgloveView(bus.robot, preview_hz)
        self._lock = threading.Lock()
        self._channels: dict[str, foxglove.Channel] = {}
        self._urdf_topic, _, self._urdf = self._view.description()
        self.port = self._server.port
        self.sent = 0
        for key in (
            keys.COLOR, keys.ROBOT_CAMERA, keys.DEPTH, keys.JOINT_STATES, keys.BODY_STATE,
            keys.HAND_POSE, keys.LANDMARKS,
        ):  # fmt: skip
            bus.subscribe_raw(key.key(bus.robot), self.on_message)

    def _channel(self, topic: str, schema_name: str) -> foxglove.Channel:
        if topic not in self._channels:
            data = (
                foxglove_view.schema(schema_name.removeprefix("foxglove."))
                if schema_name.startswith("foxglove.")
                else foxglove_view.DESCRIPTION_SCHEMA
            )
            schema = foxglove.Schema(
                name=schema_name, encoding="jsonschema", data=json.dumps(data).encode()
            )
            self._channels[topic] = foxglove.Channel(topic, message_encoding="json", schema=schema)
        return self._channels[topic]

    def on_message(self, key: str, payload: bytes) -> None:
        try:
            model = MESSAGE_TYPES[peek_type(payload)]
            msg = decode(payload, model)
        except (DecodeError, KeyError):
            return
        now = time.time_ns()
        with self._lock:
            out = self._view.add(key, msg, now)
            for topic, schema_name, body in out:
                self._channel(topic, schema_name).log(json.dumps(body).encode(), log_time=now)
                self.sent += 1

    def publish_description(self) -> None:
        """The URDF, again (a client that joins later gets it within a few seconds)."""
        with self._lock:
            self._channel(self._urdf_topic, "std_msgs/String").log(
                json.dumps(self._urdf).encode(), log_time=time.time_ns()
            )

    def close(self) -> None:
        self._server.stop()
