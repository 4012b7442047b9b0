"""Live parameters over real Zenoh: a service in its runner, a client on another session.

Gets answer from the settings in force; a set is validated by the service's own settings model
and its own rule, applied between two ticks as a whole, answered with the new value or a
one-line error, and logged.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Iterator
from typing import ClassVar

import pytest
from pydantic import Field, model_validator

from hyperpalm_runtime import HyperpalmSettings, Service, ServiceRunner
from hyperpalm_runtime.params import ParamClient
from hyperpalm_runtime.testing import loopback_router, peer_settings, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import keys

pytestmark = pytest.mark.integration


class ToySettings(HyperpalmSettings):
    gain: float = Field(default=1.0, ge=0.0, le=10.0)
    low: float = 0.0
    high: float = 1.0
    limit: float = Field(default=5.0, gt=0.0)
    driver: str = "fake"

    @model_validator(mode="after")
    def _ordered(self) -> ToySettings:
        if self.low > self.high:
            raise ValueError("low must not exceed high")
        return self


class ToyService(Service):
    name = "toy"
    rate_hz = 200.0
    live_settings: ClassVar[tuple[str, ...]] = ("gain", "low", "high", "limit")

    def __init__(self, bus: ZenohBus, settings: ToySettings) -> None:
        super().__init__(bus)
        self.settings = settings
        self.seen: list[ToySettings] = []
        self.lock = threading.Lock()

    def tick(self, now_ns: int) -> None:
        s = self.settings
        with self.lock:
            self.seen.append(s)

    def apply_settings(self, new: HyperpalmSettings) -> None:
        assert isinstance(new, ToySettings)
        self.settings = new

    def refuse_settings(self, old: HyperpalmSettings, new: HyperpalmSettings) -> str:
        assert isinstance(old, ToySettings) and isinstance(new, ToySettings)
        return "limit may only go down while running" if new.limit > old.limit else ""


@pytest.fixture
def running() -> Iterator[tuple[ToyService, ParamClient]]:
    with loopback_router() as endpoint:
        service_bus = ZenohBus(peer_settings(endpoint))
        client_bus = ZenohBus(peer_settings(endpoint))
        svc = ToyService(service_bus, ToySettings())
        runner = ServiceRunner(svc)
        thread = threading.Thread(target=runner.run, daemon=True)
        thread.start()
        client = ParamClient(client_bus, source="operator-test")
        try:
            assert wait_for(lambda: client.get("toy", timeout_s=0.5) is not None, timeout_s=20)
            yield svc, client
        finally:
            runner.stop()
            thread.join(5)
            client_bus.close()
            service_bus.close()


def test_get_all_and_one(running: tuple[ToyService, ParamClient]) -> None:
    _, client = running
    every = client.get("toy")
    assert every is not None and every.ok and every.service == "toy"
    assert every.values_json == {
        "gain": "1.0",
        "low": "0.0",
        "high": "1.0",
        "limit": "5.0",
        "driver": '"fake"',
    }
    assert set(every.live) == {"gain", "low", "high", "limit"}
    one = client.get("toy", "gain")
    assert one is not None and one.ok and one.values_json == {"gain": "1.0"}
    missing = client.get("toy", "nope")
    assert missing is not None and not missing.ok and "no setting 'nope'" in missing.error
    assert client.get("someone_else", timeout_s=0.5) is None


def test_set_applies_between_ticks_and_answers_the_new_value(
    running: tuple[ToyService, ParamClient], caplog: pytest.LogCaptureFixture
) -> None:
    svc, client = running
    with caplog.at_level(logging.INFO, logger="hyperpalm.params"):
        reply = client.set("toy", "gain", 2.5)
    assert reply is not None and reply.ok, reply
    assert reply.values_json == {"gain": "2.5"}
    assert svc.settings.gain == 2.5
    assert wait_for(lambda: bool(svc.seen) and svc.seen[-1].gain == 2.5, timeout_s=5)
    assert any("gain = 2.5 (was 1.0), set by operator-test" in r.message for r in caplog.records)
    # The loop saw either the old object or the new one, never a half-made one (on a loaded
    # machine its first tick may come only after the set: then it saw the new one alone).
    with svc.lock:
        gains = [s.gain for s in svc.seen]
    assert set(gains) <= {1.0, 2.5} and gains[-1] == 2.5 and gains == sorted(gains)


@pytest.mark.parametrize(
    ("name", "value", "error"),
    [
        ("gain", 11.0, "gain: Input should be less than or equal to 10"),
        ("gain", "fast", "gain: Input should be a valid number"),
        ("low", 2.0, "low must not exceed high"),  # the model's own validator
        ("limit", 6.0, "limit may only go down while running"),  # the service's own rule
        ("driver", "real", "driver is read at start only"),
        ("nope", 1, "toy has no setting 'nope'"),
    ],
)
def test_refused_sets_say_why_in_one_line_and_change_nothing(
    running: tuple[ToyService, ParamClient],
    caplog: pytest.LogCaptureFixture,
    name: str,
    value: object,
    error: str,
) -> None:
    svc, client = running
    before = svc.settings
    with caplog.at_level(logging.WARNING, logger="hyperpalm.params"):
        reply = client.set("toy", name, value)
    assert reply is not None and not reply.ok
    assert error in reply.error and "\n" not in reply.error
    assert svc.settings is before
    assert any("refused" in r.message for r in caplog.records)


def test_tightening_is_allowed(running: tuple[ToyService, ParamClient]) -> None:
    _, client = running
    reply = client.set("toy", "limit", 3.0)
    assert reply is not None and reply.ok and reply.values_json == {"limit": "3.0"}
    again = client.get("toy", "limit")
    assert again is not None and again.values_json == {"limit": "3.0"}


def test_each_set_that_took_effect_is_announced_with_every_setting(
    running: tuple[ToyService, ParamClient],
) -> None:
    _, client = running
    changed = client.bus.events(keys.PARAMS_CHANGED)
    key = keys.PARAMS_CHANGED.key(client.bus.robot, service="toy")
    assert wait_for(lambda: client.bus.has_subscribers(key), timeout_s=10)
    refused = client.set("toy", "gain", 11.0)
    assert refused is not None and not refused.ok
    reply = client.set("toy", "high", 2.0)
    assert reply is not None and reply.ok
    got: list[object] = []

    def announced() -> bool:
        got.extend(changed.drain())
        return bool(got)

    assert wait_for(announced, timeout_s=10)
    (notice,) = got  # the refused set announced nothing
    assert isinstance(notice, type(reply)) and notice.service == "toy" and notice.ok
    assert notice.values_json["high"] == "2.0" and notice.values_json["gain"] == "1.0"
    assert set(notice.values_json) == set(ToySettings.model_fields)


def test_keys_are_under_the_robot() -> None:
    assert keys.params_key("hp1", "modes") == "hyperpalm/hp1/params/modes"
    assert keys.params_set_key("hp1", "modes") == "hyperpalm/hp1/params/modes/set"
