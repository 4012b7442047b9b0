"""The codec's fast paths (number vectors passed through whole) write the same bytes and read
the same messages as walking every value, and still refuse over-deep nesting."""

from __future__ import annotations

from typing import Any

import msgpack
import numpy as np
import pytest

from hyperpalm_schemas import codec
from hyperpalm_schemas.codec import MAX_DEPTH, DecodeError, decode, encode
from hyperpalm_schemas.samples import examples, same


def strip_every_value(value: Any, arrays: list[np.ndarray]) -> Any:
    """The walk ``encode`` did before its fast path: every value, every list rebuilt."""
    if isinstance(value, np.ndarray):
        arrays.append(np.ascontiguousarray(value))
        return {"__nd__": len(arrays) - 1}
    if isinstance(value, dict):
        return {k: strip_every_value(v, arrays) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strip_every_value(v, arrays) for v in value]
    return value


@pytest.mark.parametrize("message", examples(), ids=lambda m: type(m).__name__)
def test_encode_writes_the_bytes_of_the_full_walk(
    message: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    fast = encode(message)
    monkeypatch.setattr(codec, "_strip", strip_every_value)
    assert fast == encode(message)
    assert same(decode(fast, type(message)), message)


def nested(depth: int, leaf: Any) -> Any:
    value = leaf
    for _ in range(depth):
        value = [value]
    return value


def payload_with_body(body: Any) -> bytes:
    header = msgpack.packb({"t": "X", "d": body, "a": []})
    return codec._PREFIX.pack(codec.MAGIC, len(header)) + header


@pytest.mark.parametrize("depth", [MAX_DEPTH - 2, MAX_DEPTH - 1, MAX_DEPTH, MAX_DEPTH + 1])
def test_depth_limit_is_where_it_was(depth: int) -> None:
    """A body is a dict (level 0); a scalar at level MAX_DEPTH is allowed, one below is not."""
    for leaf in ([1.0, 2.0], {"k": 1}):
        body = {"x": nested(depth, leaf)}
        # the leaf container sits at level depth + 1, its scalars at depth + 2
        too_deep = depth + 2 > MAX_DEPTH
        if too_deep:
            with pytest.raises(DecodeError, match="nested deeper"):
                codec._restore(body, [])
        else:
            assert codec._restore(body, []) == body
    payload = payload_with_body({"x": nested(MAX_DEPTH + 5, 1.0)})
    with pytest.raises(DecodeError):
        decode(payload, type(examples()[0]))
