"""The console service: turns the bus into one live page, and the page's buttons into e-stops.

Bus callbacks only fill Latest/Fifo channels. ``tick`` (30 Hz) drains them, builds the page
state at ``state_hz`` and gates camera frames at ``video_fps``, then posts both to the server
thread, which pushes the newest of each to every browser.
"""

from __future__ import annotations

import json
import logging
import threading
import time
from typing import Any, ClassVar

from pydantic import ValidationError

from hyperpalm_console.access import is_loopback
from hyperpalm_console.health import HealthBoard
from hyperpalm_console.latency import LatencyBoard, RateMeter
from hyperpalm_console.legs import legs_view
from hyperpalm_console.overlay import OverlayPairer
from hyperpalm_console.params_panel import ParamPanel
from hyperpalm_console.preview_view import preview_view
from hyperpalm_console.server import ConsoleServer, pack_frame
from hyperpalm_console.settings import ConsoleSettings
from hyperpalm_console.video import FrameGate
from hyperpalm_runtime import Bus, Latest, Service, run_service
from hyperpalm_runtime.config_errors import exit_on_config_error
from hyperpalm_schemas import (
    ColorFrame,
    CommandPreview,
    EStop,
    EStopReset,
    Header,
    HealthStatus,
    JointStates,
    JointTargets,
    Message,
    PreviewConfirm,
    keys,
)
from hyperpalm_schemas.keys import Topic

log = logging.getLogger("hyperpalm.console")

SHOWN: dict[str, Topic[Any]] = {
    "landmarks": keys.LANDMARKS,
    "gesture": keys.GESTURE,
    "enrol": keys.ENROL,
    "hand_pose": keys.HAND_POSE,
    "mode": keys.MODE_STATE,
    "body_command": keys.BODY_COMMAND,
    "joint_targets": keys.JOINT_TARGETS,
    "joint_states": keys.JOINT_STATES,
    "body_state": keys.BODY_STATE,
    "safety": keys.SAFETY_STATE,
}
"""Page field -> topic, for every message shown as values."""
CAMERAS: dict[str, Topic[ColorFrame]] = {"hand": keys.COLOR, "robot": keys.ROBOT_CAMERA}
FRAME_TAG = {"hand": b"H", "robot": b"R"}
"""First byte of a binary WebSocket message: which camera the frame is from."""


class ConsoleService(Service):
    """Serves the operator console; ``serve=False`` keeps it off the network for unit tests."""

    name: ClassVar[str] = "console"
    rate_hz: ClassVar[float | None] = 30.0

    def __init__(self, bus: Bus, settings: ConsoleSettings, serve: bool = True) -> None:
        super().__init__(bus)
        self.settings = settings
        self._header_lock = threading.Lock()  # headers are made by the tick and server threads
        self.values: dict[str, Latest[Message]] = {
            field: bus.latest(topic, wake=False) for field, topic in SHOWN.items()
        }
        self.frames: dict[str, Latest[ColorFrame]] = {
            cam: bus.latest(topic, wake=False) for cam, topic in CAMERAS.items()
        }
        self.health_in = bus.events(keys.HEALTH, wake=False)
        # Every landmark message, not only the newest: the overlay needs each frame's own.
        self.landmark_log = bus.events(keys.LANDMARKS, maxlen=64, wake=False)
        self.pairer = OverlayPairer(int(settings.overlay_wait_ms * 1e6))
        self.gates = {
            cam: FrameGate(settings.video_fps, settings.jpeg_quality, settings.max_video_width)
            for cam in CAMERAS
        }
        self.latency = LatencyBoard()
        self.rates = RateMeter()
        self.services = HealthBoard()
        self.current: dict[str, Message] = {}
        self.frame_info: dict[str, dict[str, Any]] = {}
        self.last_state: dict[str, Any] = {}
        self.last_frames: dict[str, bytes] = {}
        self.estops_sent = 0
        self.resets_sent = 0
        self.confirms_sent = 0
        self.preview_in = bus.latest(keys.PREVIEW, wake=False)
        self.preview: CommandPreview | None = None
        self._next_state_ns = 0
        self._alive_lock = threading.Lock()
        self._alive: set[str] | None = None
        self._stop = threading.Event()
        self.server: ConsoleServer | None = None
        self.params = ParamPanel(bus, settings.params_period_s, settings.params_file)
        if serve:
            self.params.start()
            self.server = ConsoleServer(
                settings.host, settings.port, self.handle_command, settings.allowed_hosts
            )
            self.server.start()
            if not is_loopback(settings.host) and not settings.allowed_hosts:
                log.warning(
                    "console bound to %s but allowed_hosts is empty: other machines get 403 "
                    "until the name they open the page by is listed",
                    settings.host,
                )
            threading.Thread(target=self._poll_alive_loop, daemon=True).start()
            print(f"HyperPalm console: {self.url}", flush=True)

    @property
    def url(self) -> str:
        port = self.server.port if self.server else self.settings.port
        # Bound to every address: print the loopback one of that family (always allowed).
        host = {"0.0.0.0": "127.0.0.1", "": "127.0.0.1", "::": "::1"}.get(
            self.settings.host, self.settings.host
        )
        return f"http://[{host}]:{port}/" if ":" in host else f"http://{host}:{port}/"

    def header(self, origin_stamp_ns: int = 0) -> Header:
        with self._header_lock:
            return super().header(origin_stamp_ns)

    # --- inputs ------------------------------------------------------------------------
    def tick(self, now_ns: int) -> None:
        for field, chan in self.values.items():
            msg = chan.take()
            if msg is not None:
                self.current[field] = msg
                self.latency.add(SHOWN[field].name, msg.header)
        shown = self.preview_in.take()
        if shown is not None:
            self.preview = shown
        for health in self.health_in.drain():
            self.services.add(health)
        with self._alive_lock:
            alive = self._alive
        if alive is not None:
            self.services.set_alive(alive)
        for lm in self.landmark_log.drain():
            self.pairer.add_landmarks(lm)
        ready: list[tuple[str, dict[str, Any], bytes]] = []
        for cam, frames in self.frames.items():
            frame = frames.take()
            if frame is None:
                continue
            self.latency.add(CAMERAS[cam].name, frame.header)
            jpeg = self.gates[cam].offer(frame, now_ns)
            if jpeg is None:
                continue
            meta = {"camera": cam, "width": frame.width, "height": frame.height,
                    "seq": frame.header.seq, "stamp_ns": frame.header.stamp_ns}  # fmt: skip
            if cam == "hand":
                capture = frame.header.origin_stamp_ns or frame.header.stamp_ns
                held = self.pairer.add_frame(frame.header.seq, capture, jpeg, meta, now_ns)
                ready += [("hand", m, j) for m, j in held]
            else:
                ready.append((cam, meta, jpeg))
        ready += [("hand", m, j) for m, j in self.pairer.poll(now_ns)]
        for cam, meta, jpeg in ready:
            self.frame_info[cam] = {k: v for k, v in meta.items() if k != "overlay"}
            self.last_frames[cam] = jpeg
            if self.server is not None:
                self.server.post(cam, pack_frame(FRAME_TAG[cam], meta, jpeg))
        if now_ns >= self._next_state_ns:
            self._next_state_ns = now_ns + int(1e9 / self.settings.state_hz)
            self.last_state = self.state(now_ns)
            if self.server is not None:
                self.server.post("state", json.dumps(self.last_state, separators=(",", ":")))

    def poll_alive(self) -> None:
        """Ask which liveliness tokens are up (blocks up to ~0.5 s on Zenoh: not in tick)."""
        pattern = f"{keys.ROOT}/{self.bus.robot}/" + keys.ALIVE.replace("{service}", "*")
        found = self.bus.alive(pattern)
        with self._alive_lock:
            self._alive = found

    def _poll_alive_loop(self) -> None:
        while not self._stop.wait(0.0 if self._alive is None else self.settings.alive_period_s):
            try:
                self.poll_alive()
            except Exception as exc:  # the bus closing at shutdown, or a transient error
                log.debug("liveliness poll failed: %s", exc)
                time.sleep(self.settings.alive_period_s)

    # --- the page's state --------------------------------------------------------------
    def state(self, now_ns: int) -> dict[str, Any]:
        """Everything the page shows except the JPEGs, as JSON-ready values."""
        stale = self.settings.stale_s
        values: dict[str, Any] = {}
        ages: dict[str, float] = {}
        for field, msg in self.current.items():
            values[field] = msg.model_dump(mode="json", exclude={"header"})
            ages[field] = round((now_ns - msg.header.stamp_ns) / 1e6, 1)
        joints = self.current.get("joint_states")
        targets = self.current.get("joint_targets")
        legs = legs_view(joints.positions_rad) if isinstance(joints, JointStates) else None
        if legs is not None and isinstance(targets, JointTargets):
            legs["target_chains"] = legs_view(targets.positions_rad)["chains"]
        shown = self.preview
        preview = None
        if shown is not None and now_ns - shown.header.stamp_ns <= stale * 1e9:
            preview = preview_view(shown)
            preview["age_ms"] = round((now_ns - shown.header.stamp_ns) / 1e6, 1)
        return {
            "type": "state",
            "robot": self.bus.robot,
            "now_ms": now_ns // 1_000_000,
            "stale_s": stale,
            "values": values,
            "ages_ms": ages,
            "legs": legs,
            "preview": preview,
            "frames": self.frame_info,
            "latency": self.latency.report(now_ns, stale),
            "rates_hz": self.rates.update(now_ns, self._counts()),
            "services": self.services.report(now_ns, stale),
            "params": self.params.report(),
            "console": {
                "estops_sent": self.estops_sent,
                "resets_sent": self.resets_sent,
                "confirms_sent": self.confirms_sent,
                "clients": self.server.clients if self.server else 0,
            },
        }

    def _counts(self) -> dict[str, int]:
        chans: list[tuple[str, Latest[Any]]] = [(SHOWN[f].name, c) for f, c in self.values.items()]
        chans += [(CAMERAS[cam].name, c) for cam, c in self.frames.items()]
        return {name: chan.received for name, chan in chans}

    # --- the page's commands -----------------------------------------------------------
    def handle_command(self, cmd: dict[str, Any]) -> dict[str, Any]:
        """An e-stop always goes out; a reset only with ``confirm`` exactly true, naming the
        latch it clears (``latch_id``, '' when the page showed none: the bridge refuses it).

        The server has already refused any command but an e-stop without a page token.
        """
        kind = cmd.get("type")
        reason = str(cmd.get("reason") or "operator console")[:200]
        if kind == "estop":
            self.bus.publish(keys.ESTOP, EStop(header=self.header(), reason=reason))
            self.estops_sent += 1
            log.warning("e-stop sent from the console: %s", reason)
            return {"ok": True}
        if kind == "reset":
            if cmd.get("confirm") is not True:
                return {"ok": False, "error": "a reset needs confirm: true"}
            latch_id = cmd.get("latch_id")
            latch_id = "" if latch_id is None else latch_id
            if not isinstance(latch_id, str):
                return {"ok": False, "error": "latch_id must be a string"}
            try:
                msg = EStopReset(
                    header=self.header(), reason=reason, confirm=True, latch_id=latch_id
                )
            except ValidationError:
                return {"ok": False, "error": "latch_id is not a valid latch id"}
            self.bus.publish(keys.ESTOP_RESET, msg)
            self.resets_sent += 1
            log.warning("e-stop reset of latch %r sent from the console: %s", latch_id, reason)
            return {"ok": True}
        if kind == "preview_confirm":
            engagement = cmd.get("engagement")
            if isinstance(engagement, bool) or not isinstance(engagement, int) or engagement < 0:
                return {"ok": False, "error": "engagement must be the previewed one's number"}
            confirm = PreviewConfirm(header=self.header(), confirm=True, engagement=engagement)
            self.bus.publish(keys.PREVIEW_CONFIRM, confirm)
            self.confirms_sent += 1
            log.info("preview of engagement %d confirmed from the console", engagement)
            return {"ok": True}
        if kind == "preview_set":
            on = cmd.get("on")
            if not isinstance(on, bool):
                return {"ok": False, "error": "on must be true or false"}
            return self.params.submit_set("modes", "preview", on)
        if kind == "param_set":
            return self.params.submit_set(cmd.get("service"), cmd.get("name"), cmd.get("value"))
        if kind == "param_save":
            return self.params.submit_save()
        return {"ok": False, "error": f"unknown command {kind!r}"}

    def health(self) -> tuple[HealthStatus, str]:
        if self.server is not None and not self.server.alive:
            return HealthStatus.ERROR, "web server stopped"
        return HealthStatus.OK, self.url if self.server else ""

    def close(self) -> None:
        self._stop.set()
        self.params.stop()
        if self.server is not None:
            self.server.stop()


def main() -> None:
    with exit_on_config_error("hyperpalm-console"):
        settings = ConsoleSettings()  # before Zenoh is even opened
    run_service(lambda bus: ConsoleService(bus, settings), nice=settings.nice)
