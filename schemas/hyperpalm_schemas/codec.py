"""The one wire format: a small msgpack header, then each numpy array as raw, aligned bytes.

Layout: MAGIC (4 bytes) | header length (u32 LE) | msgpack header | padding | array bytes...
Arrays are decoded with ``np.frombuffer`` over the payload, so pixels are never copied.
"""

from __future__ import annotations

import re
import struct
from typing import Any, TypeVar

import msgpack
import numpy as np
from pydantic import ValidationError

from hyperpalm_schemas.base import Message
from hyperpalm_schemas.header import SCHEMA_VERSION

MAGIC = b"HPM1"
_ALIGN = 16
_PREFIX = struct.Struct("<4sI")
MAX_HEADER_BYTES = 1 << 20
MAX_DEPTH = 16
"""Nesting deeper than any message has: a deeper body is refused before it can exhaust the
interpreter's recursion limit (a 1 KB payload can nest 500 deep)."""
_ZEROS = bytes(_ALIGN)
M = TypeVar("M", bound=Message)
_DTYPE = re.compile(r"[<>|=]?[biuf][1248]")
"""Plain numeric dtypes only, as ``encode`` writes them (``a.dtype.str``): no objects, no
structured or sub-array types, whose strings numpy would parse as code."""


class DecodeError(ValueError):
    """The payload is not a valid message of the expected type."""


_LEAVES = frozenset({int, float, str, bool, bytes, type(None)})
"""Types that pass through ``_strip`` and ``_restore`` as they are (exact types: an enum or a
numpy scalar still takes the general path)."""


def _strip(value: Any, arrays: list[np.ndarray]) -> Any:
    if isinstance(value, np.ndarray):
        arrays.append(np.ascontiguousarray(value))
        return {"__nd__": len(arrays) - 1}
    if isinstance(value, dict):
        return {k: v if type(v) in _LEAVES else _strip(v, arrays) for k, v in value.items()}
    if isinstance(value, list | tuple):
        # A vector of numbers, the common case, goes out as it is: msgpack packs a tuple as
        # it packs a list.
        if all(type(v) in _LEAVES for v in value):
            return value
        return [_strip(v, arrays) for v in value]
    return value


def _restore(value: Any, arrays: list[np.ndarray], depth: int = 0) -> Any:
    if depth > MAX_DEPTH:
        raise DecodeError(f"nested deeper than {MAX_DEPTH}")
    # Leaves one level down are returned as they are while that level is still allowed.
    shallow = depth < MAX_DEPTH
    if isinstance(value, dict):
        if "__nd__" in value and len(value) == 1:
            return arrays[value["__nd__"]]
        return {
            k: v if shallow and type(v) in _LEAVES else _restore(v, arrays, depth + 1)
            for k, v in value.items()
        }
    if isinstance(value, list):
        if shallow and all(type(v) in _LEAVES for v in value):
            return value
        return [_restore(v, arrays, depth + 1) for v in value]
    return value


def encode(message: Message) -> bytes:
    """Serialise a message to bytes for ``put``."""
    arrays: list[np.ndarray] = []
    body = _strip(message.model_dump(mode="python"), arrays)
    offsets: list[list[Any]] = []
    pos = 0
    for a in arrays:
        pos = -(-pos // _ALIGN) * _ALIGN
        offsets.append([a.dtype.str, list(a.shape), pos, a.nbytes])
        pos += a.nbytes
    header = msgpack.packb({"t": type(message).__name__, "d": body, "a": offsets})
    start = _PREFIX.size + len(header)
    base = -(-start // _ALIGN) * _ALIGN
    # One join, one copy of each array: no zero-filled buffer, no second copy into bytes.
    parts: list[bytes | memoryview] = [_PREFIX.pack(MAGIC, len(header)), header]
    end = start
    for a, (_dt, _shape, off, nbytes) in zip(arrays, offsets, strict=True):
        parts.append(_ZEROS[: base + off - end])
        parts.append(a.reshape(-1).view(np.uint8).data)
        end = base + off + nbytes
    if not arrays and base > start:
        parts.append(_ZEROS[: base - start])
    return b"".join(parts)


def peek_type(payload: bytes | memoryview) -> str:
    """The message type name in a payload, without validating it."""
    return str(_unpack(payload)[0]["t"])


def peek_stamp(payload: bytes | memoryview) -> int:
    """The header stamp in a payload, without validating the message."""
    body = _unpack(payload)[0]["d"]
    stamp = body.get("header", {}).get("stamp_ns") if isinstance(body, dict) else None
    if not isinstance(stamp, int):
        raise DecodeError("no header stamp")
    return stamp


def _unpack(payload: bytes | memoryview) -> tuple[dict[str, Any], int]:
    if len(payload) < _PREFIX.size:
        raise DecodeError("payload too short")
    magic, hlen = _PREFIX.unpack_from(payload, 0)
    if magic != MAGIC:
        raise DecodeError(f"bad magic {magic!r}")
    if hlen > MAX_HEADER_BYTES or _PREFIX.size + hlen > len(payload):
        raise DecodeError("bad header length")
    try:
        header = msgpack.unpackb(payload[_PREFIX.size : _PREFIX.size + hlen], strict_map_key=False)
    except Exception as exc:
        raise DecodeError(f"bad msgpack header: {exc}") from exc
    if not isinstance(header, dict) or not {"t", "d", "a"} <= header.keys():
        raise DecodeError("header lacks t/d/a")
    start = _PREFIX.size + hlen
    return header, -(-start // _ALIGN) * _ALIGN


def decode(payload: bytes | memoryview, expected: type[M]) -> M:
    """Parse and validate a payload as ``expected``; raise DecodeError on anything wrong."""
    header, base = _unpack(payload)
    if header["t"] != expected.__name__:
        raise DecodeError(f"expected {expected.__name__}, got {header['t']!r}")
    arrays: list[np.ndarray] = []
    try:
        for dtype, shape, off, nbytes in header["a"]:
            if not isinstance(dtype, str) or not _DTYPE.fullmatch(dtype):
                raise DecodeError(f"unsupported array dtype {dtype!r}")
            dt = np.dtype(dtype)
            count = int(np.prod(shape, dtype=np.int64)) if shape else 1
            if count * dt.itemsize != nbytes or base + off + nbytes > len(payload) or off < 0:
                raise DecodeError("array bounds do not match the payload")
            arrays.append(
                np.frombuffer(payload, dtype=dt, count=count, offset=base + off).reshape(shape)
            )
    except (TypeError, ValueError) as exc:
        raise DecodeError(f"bad array table: {exc}") from exc
    try:
        body = _restore(header["d"], arrays)
    except (IndexError, TypeError) as exc:  # an array reference the table does not have
        raise DecodeError(f"bad array reference: {exc}") from exc
    if not isinstance(body, dict):
        raise DecodeError("body is not a mapping")
    version = (
        body.get("header", {}).get("schema_version")
        if isinstance(body.get("header"), dict)
        else None
    )
    if version != SCHEMA_VERSION:
        raise DecodeError(f"schema version {version!r}, this build speaks {SCHEMA_VERSION}")
    try:
        return expected.model_validate(body)
    except (ValidationError, RecursionError) as exc:
        raise DecodeError(str(exc)[:2000]) from exc


def restamp(payload: bytes | memoryview, stamp_ns: int) -> bytes:
    """The same message stamped ``stamp_ns``, its ``origin_stamp_ns`` (unless 0 = none) moved
    by as much, so the latency between them is kept; the arrays are copied, never decoded.

    A replay uses it to make recorded traffic look sent now, with the latencies it had.
    """
    header, base = _unpack(payload)
    body = header["d"]
    stamps = body.get("header") if isinstance(body, dict) else None
    if not isinstance(stamps, dict) or not isinstance(stamps.get("stamp_ns"), int):
        raise DecodeError("no header stamp to move")
    shift_ns = stamp_ns - stamps["stamp_ns"]
    stamps["stamp_ns"] = max(0, stamp_ns)
    origin = stamps.get("origin_stamp_ns", 0)
    if isinstance(origin, int) and origin > 0:
        stamps["origin_stamp_ns"] = max(0, origin + shift_ns)
    packed = msgpack.packb(header)
    start = _PREFIX.size + len(packed)
    new_base = -(-start // _ALIGN) * _ALIGN
    arrays = memoryview(payload)[base:]
    return b"".join((_PREFIX.pack(MAGIC, len(packed)), packed, _ZEROS[: new_base - start], arrays))
