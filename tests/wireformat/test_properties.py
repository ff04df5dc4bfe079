"""Property tests of the codec: round trips, chunking, and robustness against any input.

CI runs 10,000 examples per property (HYPOTHESIS_PROFILE=ci, the default when CI is set).
"""

from __future__ import annotations

import contextlib

import pytest
from google.protobuf.message import Message
from hypothesis import given
from hypothesis import strategies as st

from tests.support.wire_strategies import any_message
from wireformat.codec import CryptoSettings, MessageCodec
from wireformat.crypto import Cipher, Decryptor
from wireformat.errors import LengthMismatch, ProtocolError
from wireformat.frame import (
    MAX_DATAGRAM,
    StreamDecoder,
    decode_datagram,
    decode_datagram_v1,
    encode_frame,
)
from wireformat.registry import default_registry

REGISTRY = default_registry()
keys = st.text(min_size=1, max_size=16)
ciphers = st.sampled_from(list(Cipher))
pytestmark = pytest.mark.timeout(600)


@given(message=any_message(), cipher=ciphers, key=keys)
def test_any_message_round_trips_through_every_cipher(
    message: Message, cipher: Cipher, key: str
) -> None:
    crypto = CryptoSettings(key, cipher) if cipher else None
    frame = MessageCodec(crypto=crypto).encode(message)
    receiver = MessageCodec(crypto=crypto)
    if len(frame) <= MAX_DATAGRAM:
        assert receiver.decode(frame) == message
        frame_info, again = receiver.decode_with_frame(frame)
        assert again == message and frame_info.cipher == cipher
    else:
        with pytest.raises(LengthMismatch):
            receiver.decode(frame)
    if not cipher:  # streams are plaintext and have no size limit
        (decoded,) = StreamDecoder().feed(frame)
        assert REGISTRY.parse(decoded.comp_id, decoded.msg_type, decoded.payload) == message


@given(
    messages=st.lists(any_message(), max_size=6),
    cuts=st.lists(st.integers(0, 4000), max_size=12),
)
def test_any_chunking_decodes_to_the_same_frames(messages: list[Message], cuts: list[int]) -> None:
    codec = MessageCodec()
    stream = b"".join(codec.encode(m) for m in messages)
    points = sorted({c % (len(stream) + 1) for c in cuts})
    chunks = [stream[a:b] for a, b in zip([0, *points], [*points, len(stream)], strict=True)]
    decoder = StreamDecoder()
    frames = [f for chunk in chunks for f in decoder.feed(chunk)]
    assert [REGISTRY.parse(f.comp_id, f.msg_type, f.payload) for f in frames] == messages
    assert decoder.buffered == 0


def _decoders(data: bytes) -> None:
    """Feed data to every decoder; each may only raise ProtocolError."""
    for decryptor in (None, Decryptor("randomkey")):
        try:
            frame = decode_datagram(data, decryptor)
            REGISTRY.parse(frame.comp_id, frame.msg_type, frame.payload)
        except ProtocolError:
            pass
    for crypto in (None, CryptoSettings("randomkey")):
        with contextlib.suppress(ProtocolError):
            MessageCodec(crypto=crypto).decode(data)
    try:
        frame = decode_datagram_v1(data)
        REGISTRY.parse(frame.comp_id, frame.msg_type, frame.payload)
    except ProtocolError:
        pass
    for version in (1, 2):
        decoder = StreamDecoder(version=version, max_payload=1 << 16)
        try:
            for frame in decoder.feed(data):
                with contextlib.suppress(ProtocolError):
                    REGISTRY.parse(frame.comp_id, frame.msg_type, frame.payload)
        except ProtocolError:
            pass


@given(data=st.binary(max_size=2048))
def test_arbitrary_bytes_raise_only_protocol_errors(data: bytes) -> None:
    _decoders(data)


@st.composite
def mutated_frames(draw: st.DrawFn) -> bytes:
    message = draw(any_message())
    cipher = draw(ciphers)
    crypto = CryptoSettings("randomkey", cipher) if cipher else None
    frame = bytearray(MessageCodec(crypto=crypto).encode(message))
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["flip", "insert", "delete", "truncate", "header"]))
        pos = draw(st.integers(0, max(0, len(frame) - 1)))
        if kind == "flip" and frame:
            frame[pos] ^= draw(st.integers(1, 255))
        elif kind == "insert":
            frame[pos:pos] = draw(st.binary(min_size=1, max_size=8))
        elif kind == "delete" and frame:
            del frame[pos : pos + draw(st.integers(1, 8))]
        elif kind == "truncate":
            del frame[pos:]
        elif kind == "header" and len(frame) >= 8:
            # forge a plausible header: a stray size or cipher byte is the usual corruption
            frame[1] = draw(st.integers(0, 255))
            frame[4:8] = draw(st.integers(0, 2**32 - 1)).to_bytes(4, "big")
    return bytes(frame)


@given(data=mutated_frames())
def test_mutated_frames_raise_only_protocol_errors(data: bytes) -> None:
    _decoders(data)


@given(
    comp_id=st.integers(0, 0xFFFF),
    msg_type=st.integers(0, 0xFFFF),
    payload=st.binary(max_size=200),
)
def test_any_frame_with_random_payload_raises_only_protocol_errors(
    comp_id: int, msg_type: int, payload: bytes
) -> None:
    _decoders(encode_frame(comp_id, msg_type, payload))
    _decoders(encode_frame(*sorted(REGISTRY)[msg_type % len(REGISTRY)], payload))
