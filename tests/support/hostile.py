"""Hypothesis strategies for hostile frames: any registered message type, its protobuf bytes
written by hand from the descriptor so that string fields can hold invalid UTF-8 and numbers
range over NaN, infinities and the extremes of their wire types (Python protobuf refuses to
build such messages itself). Required fields are always present, so most frames get past the
codec and reach the services' handlers, where the bugs would be.
"""

from __future__ import annotations

import struct
from typing import Any

from google.protobuf.descriptor import FieldDescriptor as F
from google.protobuf.message import Message
from hypothesis import strategies as st

from wireformat.frame import encode_frame
from wireformat.registry import MessageRegistry, default_registry

_VARINT_TYPES = {F.TYPE_INT32, F.TYPE_INT64, F.TYPE_UINT32, F.TYPE_UINT64, F.TYPE_BOOL, F.TYPE_ENUM}
_ZIGZAG = {F.TYPE_SINT32: 32, F.TYPE_SINT64: 64}
_FIXED = {
    F.TYPE_FIXED32: "<I",
    F.TYPE_SFIXED32: "<i",
    F.TYPE_FIXED64: "<Q",
    F.TYPE_SFIXED64: "<q",
    F.TYPE_FLOAT: "<f",
    F.TYPE_DOUBLE: "<d",
}
_INT_RANGES = {
    F.TYPE_INT32: (-(2**31), 2**31 - 1),
    F.TYPE_INT64: (-(2**63), 2**63 - 1),
    F.TYPE_UINT32: (0, 2**32 - 1),
    F.TYPE_UINT64: (0, 2**64 - 1),
    F.TYPE_SINT32: (-(2**31), 2**31 - 1),
    F.TYPE_SINT64: (-(2**63), 2**63 - 1),
    F.TYPE_FIXED32: (0, 2**32 - 1),
    F.TYPE_SFIXED32: (-(2**31), 2**31 - 1),
    F.TYPE_FIXED64: (0, 2**64 - 1),
    F.TYPE_SFIXED64: (-(2**63), 2**63 - 1),
    F.TYPE_BOOL: (0, 1),
    F.TYPE_ENUM: (-(2**31), 2**31 - 1),
}


def varint(value: int) -> bytes:
    value &= (1 << 64) - 1  # negative numbers go as ten-byte two's complement, as protobuf does
    out = bytearray()
    while True:
        byte = value & 0x7F
        value >>= 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


def _tag(number: int, wire_type: int) -> bytes:
    return varint(number << 3 | wire_type)


def _extreme_ints(low: int, high: int) -> st.SearchStrategy[int]:
    edges = [low, high, 0, 1, -1, low + 1, high - 1]
    return st.one_of(
        st.sampled_from([e for e in edges if low <= e <= high]), st.integers(low, high)
    )


def hostile_strings() -> st.SearchStrategy[bytes]:
    """Valid text, arbitrary bytes, and the usual suspects (NUL, U+FFFF, lone surrogates)."""
    return st.one_of(
        st.text(max_size=24).map(lambda s: s.encode("utf-8", "surrogatepass")),
        st.binary(max_size=24),
        st.sampled_from(
            [
                b"",
                b"\x00" * 200,
                "\uffff".encode() * 50,
                b"\xed\xa0\x80",
                b"\xc3\x28",
                b"\xff\xfe",
                b"C-BS",
                b"Carologistics",
                b"R1",
            ]
        ),
    )


def _floats(width: int) -> st.SearchStrategy[float]:
    largest = 3.4028234663852886e38 if width == 32 else 1.7976931348623157e308
    edges = [float("nan"), float("inf"), float("-inf"), 0.0, -0.0, largest, -largest, 5e-324]
    return st.one_of(
        st.sampled_from(edges[:-1] if width == 32 else edges),
        st.floats(width=width, allow_nan=True, allow_infinity=True),
    )


def _value(field: Any, depth: int) -> st.SearchStrategy[bytes]:
    """The encoded (tag, value) of one occurrence of ``field``."""
    number, kind = field.number, field.type
    if kind in _VARINT_TYPES:
        low, high = _INT_RANGES[kind]
        return _extreme_ints(low, high).map(lambda v: _tag(number, 0) + varint(v))
    if kind in _ZIGZAG:
        low, high = _INT_RANGES[kind]
        bits = _ZIGZAG[kind]
        return _extreme_ints(low, high).map(
            lambda v: _tag(number, 0) + varint((v << 1) ^ (v >> (bits - 1)))
        )
    if kind in _FIXED:
        fmt = _FIXED[kind]
        wire = 5 if struct.calcsize(fmt) == 4 else 1
        if kind in (F.TYPE_FLOAT, F.TYPE_DOUBLE):
            values: st.SearchStrategy[Any] = _floats(32 if kind == F.TYPE_FLOAT else 64)
        else:
            values = _extreme_ints(*_INT_RANGES[kind])
        return values.map(lambda v: _tag(number, wire) + struct.pack(fmt, v))
    if kind in (F.TYPE_STRING, F.TYPE_BYTES):
        return hostile_strings().map(lambda b: _tag(number, 2) + varint(len(b)) + b)
    if kind == F.TYPE_MESSAGE:
        return message_bytes(field.message_type, depth + 1).map(
            lambda b: _tag(number, 2) + varint(len(b)) + b
        )
    raise NotImplementedError(f"field type {kind} (groups are not used by any schema here)")


@st.composite
def _message(draw: st.DrawFn, descriptor: Any, depth: int) -> bytes:
    parts: list[bytes] = []
    for field in descriptor.fields:
        repeated = field.is_repeated
        required = field.is_required
        if field.type == F.TYPE_MESSAGE and depth >= 3 and not required:
            continue  # keep nesting shallow
        if repeated:
            count = draw(st.integers(0, 3))
        elif required:
            count = 1
        else:
            count = draw(st.integers(0, 1))
        parts += [draw(_value(field, depth)) for _ in range(count)]
    return b"".join(parts)


def message_bytes(descriptor: Any, depth: int = 0) -> st.SearchStrategy[bytes]:
    """The protobuf bytes of one hostile message of the descriptor's type."""
    return _message(descriptor, depth)


def hostile_frames(
    types: list[type[Message]] | None = None, registry: MessageRegistry | None = None
) -> st.SearchStrategy[bytes]:
    """One plaintext v2 frame of a registered type (or of ``types``) with hostile content."""
    registry = registry or default_registry()
    classes = types or [registry.message_class(key) for key in registry]

    @st.composite
    def frame(draw: st.DrawFn) -> bytes:
        cls = draw(st.sampled_from(classes))
        comp_id, msg_type = registry.key_of(cls())
        return encode_frame(comp_id, msg_type, draw(message_bytes(cls.DESCRIPTOR)))

    return frame()
