"""The console in headless Chromium, against real Zenoh on loopback.

Needs Debian's Chromium (``apt-get install -y chromium``) and the ``playwright`` package (the
console's ``test`` extra); skips cleanly without them. No browser is downloaded.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import threading
import tomllib
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from hyperpalm_console.browser import CHROMIUM_ARGS, chromium_path
from hyperpalm_console.testing import frame_messages, health, safety
from hyperpalm_robot.kinematics import standing_angles
from hyperpalm_runtime.bus import Bus
from hyperpalm_runtime.params import ParamClient
from hyperpalm_runtime.testing import free_port, loopback_router, peer_env, peer_settings, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import (
    GestureLabel,
    Header,
    HealthStatus,
    JointStates,
    ModeState,
    PreviewConfirm,
    SafetyState,
    keys,
    now_ns,
)

pytestmark = pytest.mark.integration
sync_api = pytest.importorskip("playwright.sync_api", reason="pip install playwright (test extra)")

CHROMIUM = str(chromium_path())
REPO = Path(__file__).resolve().parents[3]
ARTIFACTS = Path(os.environ.get("HYPERPALM_ARTIFACTS", REPO / "artifacts"))
HAVE_BRIDGE = importlib.util.find_spec("hyperpalm_servo_bridge.service") is not None
HAVE_MODES = importlib.util.find_spec("hyperpalm_modes") is not None
PERIOD_NS = 50_000_000
PIPELINE = ("camera", "gesture", "pose", "modes", "gait")

if not Path(CHROMIUM).is_file():
    pytest.skip(f"no Chromium at {CHROMIUM}: apt-get install -y chromium", allow_module_level=True)


def report_latency(text: str) -> None:
    """Print, and keep in artifacts/: numbers for the README, never asserted (noisy machine)."""
    print(text, end="")
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    (ARTIFACTS / "console-estop-latency.txt").write_text(text)


class Proc:
    """A child service process; its output is kept for failure messages."""

    def __init__(self, module: str, env: dict[str, str]) -> None:
        self.lines: list[str] = []
        self.p = subprocess.Popen(
            [sys.executable, "-m", module], env=env, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, text=True, bufsize=1,
        )  # fmt: skip
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.p.stdout is not None
        for line in self.p.stdout:
            self.lines.append(line.rstrip())

    def output(self) -> str:
        return "\n".join(self.lines[-40:])

    def stop(self) -> None:
        self.p.terminate()
        try:
            self.p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.p.kill()
            self.p.wait()


@pytest.fixture
def loopback() -> Iterator[tuple[str, str]]:
    """A Zenoh router on a free port and a robot id no other test uses."""
    with loopback_router() as endpoint:
        yield endpoint, "hpt" + uuid.uuid4().hex[:6]


@pytest.fixture
def console(loopback: tuple[str, str]) -> Iterator[str]:
    endpoint, robot = loopback
    env = {**peer_env(endpoint, robot), "HYPERPALM_CONSOLE_PORT": str(free_port())}
    proc = Proc("hyperpalm_console", env)
    url: list[str] = []

    def started() -> bool:
        url.extend(ln.split(": ", 1)[1] for ln in proc.lines if ln.startswith("HyperPalm console:"))
        return bool(url) or proc.p.poll() is not None

    try:
        assert wait_for(started, 60.0) and url, f"console did not start:\n{proc.output()}"
        yield url[0]
    finally:
        proc.stop()


@pytest.fixture
def browser() -> Iterator[Any]:
    with sync_api.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


def open_page(browser: Any, url: str) -> Any:
    page = browser.new_page(viewport={"width": 1500, "height": 1000})
    page.goto(url)
    page.wait_for_selector("#conn[data-state=live]", timeout=10_000)
    return page


def publish_until(bus: Bus, page: Any, stages: Any, shown: str) -> None:
    """Publish ``stages()`` (fresh stamps each time) until the page shows ``shown`` (a JS
    expression): the console's subscription may not have reached the router yet."""

    def sent_and_shown() -> bool:
        for topic, msg, params in stages():
            bus.publish(topic, msg, **params)
        return bool(page.evaluate(shown))

    assert wait_for(sent_and_shown, 15.0, period_s=0.2), f"page never showed: {shown}"


class Session:
    """Replays the scripted pipeline at 20 Hz on the bus, as live services would."""

    def __init__(self, bus: Bus, with_safety: bool = True) -> None:
        self.bus, self.with_safety = bus, with_safety
        self.stop = threading.Event()
        for name in PIPELINE:
            bus.declare_token(keys.alive_key(bus.robot, name))
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        i = 0
        while not self.stop.wait(PERIOD_NS / 1e9):
            # Frame i was captured 41 ms ago, so every stage's stamp is already in the past.
            stages = frame_messages(i, now_ns() - 41_000_000 - i * PERIOD_NS, PERIOD_NS)
            if i % 20 == 0:
                stages += [health(name, now_ns()) for name in PIPELINE]
                if self.with_safety:
                    stages.append(safety(now_ns()))
            for topic, msg, params in stages:
                self.bus.publish(topic, msg, **params)
            i += 1

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=5)


def test_page_shows_live_values_from_a_replayed_session(
    loopback: tuple[str, str], console: str, browser: Any
) -> None:
    endpoint, robot = loopback
    with ZenohBus(peer_settings(endpoint, robot)) as bus:
        session = Session(bus)
        try:
            page = open_page(browser, console)
            page.wait_for_function(
                "document.getElementById('gesture-label').textContent === 'Open'", timeout=15_000
            )
            assert page.inner_text("#mode") == "linear"
            assert page.inner_text("#phase") == "active"
            assert page.inner_text("#gesture-conf") == "93 %"
            page.wait_for_function(
                "Number(document.getElementById('hand-img').dataset.frames) >= 3"
                " && document.getElementById('robot-img').naturalWidth === 320"
                " && document.getElementById('hand-overlay').dataset.points === '21'"
                " && document.getElementById('hand-overlay').dataset.exact === 'true'"
                " && document.getElementById('legs').dataset.legs === '4'",
                timeout=10_000,
            )
            assert page.eval_on_selector("#hand-img", "i => i.naturalWidth") == 640
            # Health: the five replayed services are up, the bridge is not running.
            page.wait_for_selector("#services tr[data-service=camera][data-status=ok]")
            assert page.get_attribute("#services tr[data-service=servo_bridge]", "data-status") == (
                "down"
            )
            assert "0.45" in page.inner_text("#hand-pose")  # hand z
            assert "0.120" in page.inner_text("#body-cmd")  # vx
            assert "safety ok" in page.inner_text("#safety-badge")
            latency = page.inner_text("#latency")
            assert "landmarks" in latency and "joint states" in latency
            assert "to joint states" in page.inner_text("#e2e")
            # Live, not a snapshot: the frame number shown keeps moving.
            first = page.inner_text("#hand-cam-info")
            page.wait_for_function(
                f"document.getElementById('hand-cam-info').textContent !== {first!r}"
            )
            ARTIFACTS.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(ARTIFACTS / "console.png"), full_page=True)
            assert (ARTIFACTS / "console.png").stat().st_size > 10_000
        finally:
            session.close()


def test_reset_asks_first_and_cancel_sends_nothing(
    loopback: tuple[str, str], console: str, browser: Any
) -> None:
    endpoint, robot = loopback
    with ZenohBus(peer_settings(endpoint, robot)) as bus:
        resets = bus.events(keys.ESTOP_RESET)
        page = open_page(browser, console)
        publish_until(
            bus,
            page,
            lambda: [safety(now_ns(), estopped=True, latch_id="L42")],
            "document.getElementById('safety-badge').dataset.estopped === 'true'",
        )
        page.wait_for_selector("body[data-token=ok]")  # the page showed its token
        page.click("#reset")
        assert page.is_visible("#reset-dialog")
        assert page.inner_text("#reset-latch") == "L42"  # the latch on screen is named
        page.click("#reset-cancel")
        assert not page.is_visible("#reset-dialog")
        page.click("#reset")
        page.click("#reset-confirm")
        assert wait_for(lambda: len(resets) > 0, 10.0), "confirmed reset never arrived"
        [reset] = resets.drain()
        assert reset.confirm is True  # and the cancelled one was never sent
        assert reset.latch_id == "L42"


def test_page_turns_red_when_control_is_blocked(
    loopback: tuple[str, str], console: str, browser: Any
) -> None:
    endpoint, robot = loopback
    [mode] = [m for t, m, _ in frame_messages(0, now_ns()) if t is keys.MODE_STATE]
    assert isinstance(mode, ModeState)

    def modes(blocked: str, status: HealthStatus) -> list[Any]:
        stamp = mode.header.model_copy(update={"stamp_ns": now_ns()})
        msg = mode.model_copy(update={"blocked": blocked, "header": stamp})
        return [(keys.MODE_STATE, msg, {}), health("modes", now_ns(), status)]

    badge = "document.getElementById('control-badge')"
    with ZenohBus(peer_settings(endpoint, robot)) as bus:
        bus.declare_token(keys.alive_key(robot, "modes"))
        page = open_page(browser, console)
        publish_until(
            bus,
            page,
            lambda: modes("landmarks 9 Hz < 15 Hz", HealthStatus.OK),
            f"!{badge}.hidden && {badge}.textContent === 'cannot drive: landmarks 9 Hz < 15 Hz'",
        )
        assert page.is_visible("#control-badge")
        assert page.inner_text("#mode-blocked") == "landmarks 9 Hz < 15 Hz"
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "console-blocked.png"))
        publish_until(
            bus, page, lambda: modes("", HealthStatus.DEGRADED),
            f"!{badge}.hidden && {badge}.textContent.startsWith('modes degraded')",
        )  # fmt: skip
        publish_until(bus, page, lambda: modes("", HealthStatus.OK), f"{badge}.hidden")
        assert page.get_attribute("#control-badge", "data-blocked") == "false"


def test_bus_text_is_shown_as_text_not_markup(
    loopback: tuple[str, str], console: str, browser: Any
) -> None:
    """Markup in a message must never run in the page: a script there would hold its token."""
    endpoint, robot = loopback
    evil = '<img id="injected" src="x" onerror="window.hpInjected = 1">'
    with ZenohBus(peer_settings(endpoint, robot)) as bus:
        page = open_page(browser, console)

        def stages() -> list[Any]:
            [(topic, msg, params)] = [safety(now_ns())]
            return [(topic, msg.model_copy(update={"reason": evil}), params)]

        publish_until(
            bus, page, stages, "document.getElementById('safety').textContent.includes('<img')"
        )
        assert page.query_selector("#injected") is None
        assert page.evaluate("window.hpInjected") is None


@pytest.mark.skipif(not HAVE_BRIDGE, reason="hyperpalm_servo_bridge is not installed")
def test_estop_click_puts_the_servo_bridge_into_estop(
    loopback: tuple[str, str], console: str, browser: Any
) -> None:
    endpoint, robot = loopback
    bridge = Proc(
        "hyperpalm_servo_bridge",
        {**peer_env(endpoint, robot), "HYPERPALM_SERVO_BRIDGE_DRIVER": "dry-run"},
    )
    try:
        with ZenohBus(peer_settings(endpoint, robot)) as bus:
            states = bus.latest(keys.SAFETY_STATE)
            history = bus.events(keys.SAFETY_STATE, maxlen=10_000)
            estops = bus.events(keys.ESTOP)
            resets = bus.events(keys.ESTOP_RESET)

            def state() -> SafetyState | None:
                return states.peek()

            assert wait_for(lambda: state() is not None, 20.0), f"no bridge:\n{bridge.output()}"
            assert state().estopped is False  # type: ignore[union-attr]
            page = open_page(browser, console)
            page.wait_for_selector("#safety-badge[data-estopped=false]", timeout=10_000)
            page.click("#estop")
            assert wait_for(lambda: state().estopped, 10.0), bridge.output()  # type: ignore[union-attr]
            # Our copy of the EStop and the bridge's answer reach this test by different routes.
            assert wait_for(lambda: len(estops) > 0, 5.0), "the console's EStop never arrived"
            [sent] = estops.drain()
            assert sent.header.source == "console"
            clicked_ns = int(page.evaluate("window.hpLastSentMs")) * 1_000_000
            latched = next(m for m in history.drain() if m.estopped)
            report_latency(
                f"e-stop click -> console publishes EStop: "
                f"{(sent.header.stamp_ns - clicked_ns) / 1e6:.1f} ms\n"
                f"e-stop click -> servo bridge publishes estopped SafetyState: "
                f"{(latched.header.stamp_ns - clicked_ns) / 1e6:.1f} ms\n"
            )
            page.wait_for_selector("#safety-badge[data-estopped=true]", timeout=10_000)
            assert page.inner_text("#safety-badge") == "E-STOPPED"
            ARTIFACTS.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(ARTIFACTS / "console-estop.png"), full_page=True)
            # A confirmed reset clears it again, naming the latch the bridge reported.
            page.click("#reset")
            page.click("#reset-confirm")
            assert wait_for(lambda: not state().estopped, 10.0), bridge.output()  # type: ignore[union-attr]
            assert wait_for(lambda: len(resets) > 0, 5.0), "the console's reset never arrived"
            assert resets.drain()[0].latch_id == latched.latch_id
    finally:
        bridge.stop()


def test_estop_click_and_space_key_reach_the_bus(
    loopback: tuple[str, str], console: str, browser: Any
) -> None:
    endpoint, robot = loopback
    with ZenohBus(peer_settings(endpoint, robot)) as bus:
        estops = bus.events(keys.ESTOP)
        page = open_page(browser, console)
        t = now_ns()
        page.click("#estop")
        assert wait_for(lambda: len(estops) > 0, 10.0), "EStop never arrived"
        [msg] = estops.drain()
        assert msg.header.stamp_ns >= t and msg.reason == "operator console button"
        page.wait_for_function(
            "document.getElementById('command-status').textContent.startsWith('estop delivered')"
        )
        page.keyboard.press("Space")  # the keyboard e-stop
        assert wait_for(lambda: len(estops) > 0, 10.0), "Space did not send an EStop"


# --- the live settings panel -----------------------------------------------------------


@pytest.fixture
def stack(tmp_path: Path) -> Iterator[tuple[str, str, str, Path]]:
    """Router, the modes service and the console; yields (endpoint, robot, url, config)."""
    config = tmp_path / "hyperpalm.toml"
    # The interlock's rate and latency bounds opened up: a scripted hand on a loaded machine
    # drives modes here, and these tests are about the console, not this machine's speed.
    config.write_text(
        "[modes]\nvy_gain = 2.0\nmin_input_hz = 4.0\nmax_latency_ms = 600.0\n"
        "max_age_s = 0.5\nmax_origin_age_s = 0.6\npair_wait_s = 0.3\n"
        "hand_lost_timeout_s = 1.0\ngesture_none_timeout_s = 1.0\n"
    )
    with loopback_router() as endpoint:
        robot = "hpp" + uuid.uuid4().hex[:6]
        env = peer_env(endpoint, robot) | {
            "HYPERPALM_CONFIG": str(config),
            "HYPERPALM_REALTIME": "false",
            "HYPERPALM_CONSOLE_PORT": str(free_port()),
            "HYPERPALM_CONSOLE_PARAMS_PERIOD_S": "0.5",
        }
        modes = Proc("hyperpalm_modes", env)
        console = Proc("hyperpalm_console", env)
        url: list[str] = []

        def started() -> bool:
            found = [
                ln.split(": ", 1)[1] for ln in console.lines if ln.startswith("HyperPalm console:")
            ]
            url.extend(found)
            return bool(url) or console.p.poll() is not None

        try:
            assert wait_for(started, 60.0) and url, f"console did not start:\n{console.output()}"
            yield endpoint, robot, url[0], config
        finally:
            console.stop()
            modes.stop()


def status_says(page: Any, text: str) -> None:
    page.wait_for_function(
        f"document.getElementById('param-status').textContent.includes({text!r})",
        timeout=30_000,
    )


@pytest.mark.skipif(not HAVE_MODES, reason="hyperpalm_modes is not installed")
def test_params_panel_sets_a_running_service_and_saves_the_config(
    stack: tuple[str, str, str, Path], browser: Any
) -> None:
    """A value typed on the page takes effect in the running modes service (no restart), a
    refused one says why, and Save writes the config the next start reads."""
    endpoint, robot, url, config = stack
    page = open_page(browser, url)
    gain = "#param-modes-vx_gain"
    page.wait_for_selector(gain, timeout=60_000)  # modes answered the panel's first get
    assert page.input_value(gain) == "2.5"
    assert page.input_value("#param-modes-vy_gain") == "2"  # from the config file
    assert page.query_selector("#param-modes-robot_x_axis") is None  # start-only: not offered

    page.fill(gain, "3.5")
    page.press(gain, "Enter")
    status_says(page, "modes.vx_gain = 3.5")
    with ZenohBus(peer_settings(endpoint, robot)) as bus:
        reply = ParamClient(bus).get("modes", "vx_gain", timeout_s=10)
    assert reply is not None and reply.values_json == {"vx_gain": "3.5"}  # live, no restart

    page.fill("#param-modes-vx_max", "0.9")
    page.press("#param-modes-vx_max", "Enter")
    status_says(page, "modes.vx_max refused: vx_max: Input should be less than or equal to 0.5")
    page.wait_for_function(
        "document.getElementById('param-modes-vx_max').value === '0.3'", timeout=30_000
    )
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.locator("#params-panel").screenshot(path=str(ARTIFACTS / "console-params.png"))

    page.click("#param-save")
    status_says(page, f"modes saved to {config}")
    saved = tomllib.loads(config.read_text())["modes"]
    assert saved["vx_gain"] == 3.5 and saved["vx_max"] == 0.3 and saved["vy_gain"] == 2.0


# --- the command preview ---------------------------------------------------------------


class Robot:
    """What the legs view needs from the robot: its joints at the stance, at 10 Hz."""

    def __init__(self, bus: Bus) -> None:
        self.bus, self.stop = bus, threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        stand = [float(q) for q in standing_angles()]
        while not self.stop.wait(0.1):
            self.bus.publish(
                keys.JOINT_STATES,
                JointStates(
                    header=Header.make("servo_bridge", 1),
                    positions_rad=stand,
                    velocities_rps=[0.0] * 12,
                    efforts_nm=[0.0] * 12,
                    torque_enabled=True,
                ),
            )

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=5)


def phase_is(page: Any, phase: str) -> None:
    page.wait_for_function(
        f"document.getElementById('phase').textContent === {phase!r}", timeout=30_000
    )


@pytest.mark.skipif(not HAVE_MODES, reason="hyperpalm_modes is not installed")
def test_a_real_engagement_is_held_drawn_as_a_ghost_and_released_by_confirm(
    stack: tuple[str, str, str, Path], browser: Any
) -> None:
    """The toggle switches the running modes service's preview on. A scripted hand then arms
    (One), engages (Open) and asks for a walk; modes itself holds the engagement and publishes
    its preview, which the page draws as a path and a ghost robot. Until CONFIRM every body
    command modes sends stands still; the click releases the walk."""
    from hyperpalm_modes.testing import HandPlayer

    endpoint, robot, url, _config = stack
    page = open_page(browser, url)
    page.wait_for_selector("#preview-toggle:not([disabled])", timeout=60_000)
    assert not page.is_checked("#preview-toggle")
    assert page.is_disabled("#preview-confirm")
    page.check("#preview-toggle")
    with ZenohBus(peer_settings(endpoint, robot)) as bus:
        client = ParamClient(bus)

        def switched_on() -> bool:
            reply = client.get("modes", "preview", timeout_s=5)
            return reply is not None and reply.values_json == {"preview": "true"}

        assert wait_for(switched_on, 30.0), "the toggle did not switch modes' preview on"
        commands = bus.events(keys.BODY_COMMAND, maxlen=10_000, wake=False)
        confirms = bus.events(keys.PREVIEW_CONFIRM)
        assert wait_for(lambda: bus.has_subscribers(keys.GESTURE.key(robot)), 30.0)
        legs, hand = Robot(bus), HandPlayer(bus).start()
        try:
            hand.show(GestureLabel.ONE)
            phase_is(page, "armed")
            hand.show(GestureLabel.OPEN)
            phase_is(page, "active")
            hand.show(GestureLabel.OPEN, (0.0, 0.0, 0.35), wobble_m=0.03)  # forward, never still
            page.wait_for_function(
                "document.getElementById('legs').dataset.ghost === '4'"
                " && document.getElementById('preview-status').dataset.holding === 'true'",
                timeout=30_000,
            )
            assert page.get_attribute("#legs", "data-preview-points") == "31"  # 1.5 s at 50 ms
            assert "engagement 1" in page.text_content("#preview-status")
            page.wait_for_function(  # the path goes forward: modes' would-be walk
                "document.getElementById('preview-cmd').textContent.includes('0.300')",
                timeout=30_000,
            )
            held = commands.drain()
            assert held and all(c.vx_mps == 0.0 for c in held), "moved before the confirm"
            ARTIFACTS.mkdir(parents=True, exist_ok=True)
            shot = {"x": 0, "y": 0, "width": 1500, "height": 1700}  # down to the legs view
            page.screenshot(path=str(ARTIFACTS / "console-preview.png"), full_page=True, clip=shot)
            page.click("#preview-confirm", timeout=30_000)
            got: list[PreviewConfirm] = []

            def confirmed() -> bool:
                got.extend(confirms.drain())
                return bool(got)

            assert wait_for(confirmed, 10.0), "CONFIRM sent no PreviewConfirm"
            assert got[0].confirm and got[0].engagement == 1
            assert wait_for(lambda: any(c.vx_mps > 0.1 for c in commands.drain()), 15.0), (
                "the confirmed walk never went out"
            )
            page.wait_for_function(
                "document.getElementById('preview-status').dataset.holding === 'false'",
                timeout=30_000,
            )
        finally:
            hand.stop()
            legs.close()
