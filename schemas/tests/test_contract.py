"""The contract: keys are valid Zenoh key expressions, messages round-trip, schemas are pinned."""

from __future__ import annotations

import math
import struct

import msgpack
import numpy as np
import pytest
import zenoh
from hypothesis import given
from hypothesis import strategies as st
from pydantic import ValidationError

from hyperpalm_schemas import (
    MESSAGE_TYPES,
    BodyCommand,
    DecodeError,
    DepthFrame,
    EStopReset,
    HandPose,
    Header,
    JointTargets,
    SafetyLayer,
    SafetyState,
    decode,
    encode,
    keys,
)
from hyperpalm_schemas.codec import _PREFIX, MAGIC
from hyperpalm_schemas.export import SNAPSHOT_DIR, rendered
from hyperpalm_schemas.samples import examples, same


@pytest.mark.parametrize("topic", keys.TOPICS, ids=lambda t: t.name)
def test_every_key_is_a_valid_key_expression(topic: keys.Topic) -> None:
    params = {p: "gait" for p in topic.params}
    for expr in (topic.key("hp1", **params), topic.pattern("hp1")):
        assert str(zenoh.KeyExpr(expr)) == expr
    assert keys.topic_for_key("hp1", topic.key("hp1", **params)) is topic


def test_keys_are_declared_once() -> None:
    names = [t.name for t in keys.TOPICS]
    assert len(names) == len(set(names))
    replies = {m.__name__ for m in keys.QUERIES.values()}
    params = {m.__name__ for pair in keys.PARAM_MESSAGES.values() for m in pair}
    assert {t.message.__name__ for t in keys.TOPICS} | replies | params == set(MESSAGE_TYPES)


def test_bad_robot_ids_are_refused() -> None:
    for bad in ("", "a/b", "*", "x$y"):
        with pytest.raises(ValueError):
            keys.COLOR.key(bad)


@pytest.mark.parametrize("message", examples(), ids=lambda m: type(m).__name__)
def test_every_message_round_trips(message) -> None:  # type: ignore[no-untyped-def]
    decoded = decode(encode(message), type(message))
    assert same(decoded, message)


def test_arrays_decode_without_copying() -> None:
    depth = next(m for m in examples() if isinstance(m, DepthFrame))
    payload = encode(depth)
    decoded = decode(payload, DepthFrame)
    assert not decoded.depth.flags.owndata
    assert np.shares_memory(decoded.depth, np.frombuffer(payload, dtype=np.uint8))


def test_json_schema_snapshot_is_current() -> None:
    for name, text in rendered().items():
        path = SNAPSHOT_DIR / name
        assert path.is_file(), f"missing snapshot {name}: run python -m hyperpalm_schemas.export"
        assert path.read_text() == text, f"{name} changed: re-export on purpose"


def _header() -> Header:
    return Header.make("test", 1)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nan_and_inf_are_rejected(bad: float) -> None:
    with pytest.raises(ValidationError):
        HandPose(header=_header(), frame_seq=0, valid=True, position_m=(bad, 0.0, 0.5))
    with pytest.raises(ValidationError):
        JointTargets(header=_header(), positions_rad=[bad] + [0.0] * 11, commander="x")


def test_wrong_shapes_and_ranges_are_rejected() -> None:
    with pytest.raises(ValidationError):
        JointTargets(header=_header(), positions_rad=[0.0] * 11, commander="x")
    with pytest.raises(ValidationError):
        JointTargets(header=_header(), positions_rad=[7.0] + [0.0] * 11, commander="x")
    with pytest.raises(ValidationError):
        DepthFrame(
            header=_header(),
            camera="c",
            frame_seq=0,
            width=4,
            height=3,
            depth_scale_m=0.001,
            depth=np.zeros((4, 3), np.uint16),
        )
    with pytest.raises(ValidationError):
        DepthFrame(
            header=_header(),
            camera="c",
            frame_seq=0,
            width=4,
            height=3,
            depth_scale_m=0.001,
            depth=np.zeros((3, 4), np.float32),
        )
    with pytest.raises(ValidationError):
        HandPose(header=_header(), frame_seq=0, valid=True, quaternion_wxyz=(2.0, 0.0, 0.0, 0.0))


def test_wrong_type_and_version_are_refused() -> None:
    sample = examples()[3]
    with pytest.raises(DecodeError):
        decode(encode(sample), HandPose)
    future = sample.header.model_copy(update={"schema_version": 99})
    newer = sample.model_copy(update={"header": future})
    with pytest.raises(DecodeError, match="schema version"):
        decode(encode(newer), type(sample))


@given(st.binary(max_size=512))
def test_garbage_never_decodes_and_never_crashes(blob: bytes) -> None:
    for model in MESSAGE_TYPES.values():
        with pytest.raises(DecodeError):
            decode(blob, model)


@given(st.integers(min_value=0, max_value=2000), st.binary(min_size=1, max_size=64))
def test_corrupted_payloads_raise_decode_error(cut: int, noise: bytes) -> None:
    for message in examples():
        payload = bytearray(encode(message))
        pos = cut % len(payload)
        payload[pos : pos + len(noise)] = noise
        try:
            decoded = decode(bytes(payload), type(message))
        except DecodeError:
            continue
        assert isinstance(decoded, type(message))  # a corruption that still validates is fine


@pytest.mark.parametrize("dtype", ["01", "O", "V8", "(2,)u1", "S4", "<M8[ns]"])
def test_an_array_table_naming_anything_but_a_plain_number_is_refused(dtype: str) -> None:
    depth = next(m for m in examples() if isinstance(m, DepthFrame))
    payload = encode(depth)
    _magic, hlen = _PREFIX.unpack_from(payload, 0)
    header = msgpack.unpackb(payload[_PREFIX.size : _PREFIX.size + hlen])
    header["a"][0][0] = dtype  # numpy parses some of these strings as code
    packed = msgpack.packb(header)
    forged = _PREFIX.pack(MAGIC, len(packed)) + packed + payload[_PREFIX.size + hlen :]
    with pytest.raises(DecodeError):
        decode(forged, DepthFrame)


@pytest.mark.parametrize("depth", [17, 200, 500, 1000])
def test_a_deeply_nested_payload_is_a_decode_error(depth: int) -> None:
    nested: list[object] = []
    for _ in range(depth):
        nested = [nested]
    body = {"t": "JointTargets", "d": {"header": {"schema_version": 1}, "names": nested}, "a": []}
    head = msgpack.packb(body)
    payload = struct.pack("<4sI", MAGIC, len(head)) + head
    assert len(payload) < 1100
    with pytest.raises(DecodeError):
        decode(payload, JointTargets)


@pytest.mark.parametrize("value", [1, 1.0, "true", "yes", "on"])
def test_booleans_are_strict_so_a_reset_is_only_confirmed_by_true(value: object) -> None:
    h = Header.make("op", 1).model_dump()
    with pytest.raises(ValidationError):
        EStopReset.model_validate({"header": h, "confirm": value, "latch_id": "x"})
    with pytest.raises(ValidationError):
        BodyCommand.model_validate({"header": h, "ttl_ms": 100, "stop": value})


def test_safety_state_following_means_torque_on_no_estop_and_tracking() -> None:
    h = Header.make("sb", 1)
    follow = SafetyState(header=h, estopped=False, torque_enabled=True, layer=SafetyLayer.NONE)
    assert follow.following
    for layer in (SafetyLayer.STARTUP_RAMP, SafetyLayer.WATCHDOG_HOLD, SafetyLayer.LEASE):
        assert not follow.model_copy(update={"layer": layer}).following
    assert not follow.model_copy(update={"torque_enabled": False}).following
    assert not follow.model_copy(update={"estopped": True}).following
    hold = follow.model_copy(update={"layer": SafetyLayer.WATCHDOG_HOLD})
    assert not hold.interrupted and not hold.ready
    for layer in (SafetyLayer.STARTUP_RAMP, SafetyLayer.WATCHDOG_SIT, SafetyLayer.ESTOP):
        assert follow.model_copy(update={"layer": layer}).interrupted
    assert follow.ready and follow.model_copy(update={"layer": SafetyLayer.CLAMP}).ready
