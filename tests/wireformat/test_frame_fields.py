"""Every field of a decoded frame and every frame-layer error, at their boundaries (wire-spec)."""

from __future__ import annotations

import struct

import pytest

from wireformat.crypto import Cipher, Decryptor, Encryptor
from wireformat.errors import CryptoModeMismatch, LengthMismatch, TruncatedFrame, UsageError
from wireformat.frame import (
    Frame,
    StreamDecoder,
    decode_datagram,
    decode_datagram_v1,
    encode_frame,
    encode_frame_v1,
)

KEY = "randomkey"


def test_datagram_frames_report_version_cipher_and_key() -> None:
    plain = bytearray(encode_frame(2000, 3, b"\x08\x01"))
    plain[0] = 5  # receivers ignore the version byte but report it
    assert decode_datagram(bytes(plain)) == Frame(2000, 3, b"\x08\x01", Cipher.NONE, 5)
    for cipher in (Cipher.AES_128_ECB, Cipher.AES_256_CBC):
        body = bytearray(encode_frame(2000, 3, b"\x08\x01", Encryptor(KEY, cipher)))
        assert decode_datagram(bytes(body), Decryptor(KEY)) == Frame(
            2000, 3, b"\x08\x01", cipher, 2
        )
        body[0] = 7
        assert decode_datagram(bytes(body), Decryptor(KEY)).version == 7


def test_datagram_errors_say_what_is_wrong() -> None:
    with pytest.raises(
        TruncatedFrame, match=r"^datagram of 11 bytes is shorter than the 12-byte minimum$"
    ):
        decode_datagram(bytes(11))
    with pytest.raises(
        LengthMismatch, match=r"^datagram of 1025 bytes exceeds the 1024-byte limit$"
    ):
        decode_datagram(encode_frame(1, 1, bytes(1013)))
    with pytest.raises(
        CryptoModeMismatch, match=r"^received plaintext frame but encryption is enabled$"
    ):
        decode_datagram(encode_frame(1, 1, b""), Decryptor(KEY))
    encrypted = encode_frame(1, 1, b"", Encryptor(KEY, Cipher.AES_128_CBC))
    with pytest.raises(
        CryptoModeMismatch,
        match=r"^received encrypted frame \(cipher 2\) but encryption is disabled$",
    ):
        decode_datagram(encrypted)
    # A body that decrypts to fewer than the 4 message-header bytes.
    ecb = Encryptor(KEY, Cipher.AES_128_ECB)
    short = bytes((2, 1, 0, 0)) + struct.pack("!I", 16) + ecb.encrypt(b"abc")
    with pytest.raises(
        TruncatedFrame, match=r"^decrypted body is shorter than the message header$"
    ):
        decode_datagram(short, Decryptor(KEY))


def test_v1_datagrams_at_their_boundaries() -> None:
    assert decode_datagram_v1(encode_frame_v1(7, 8, b"")) == Frame(7, 8, b"", Cipher.NONE, 1)
    assert decode_datagram_v1(encode_frame_v1(7, 8, b"ab")) == Frame(7, 8, b"ab", Cipher.NONE, 1)
    with pytest.raises(
        TruncatedFrame, match=r"^v1 datagram of 7 bytes is shorter than its header$"
    ):
        decode_datagram_v1(bytes(7))
    with pytest.raises(LengthMismatch, match=r"^v1 payload_size 3 but 2 bytes follow$"):
        decode_datagram_v1(struct.pack("!HHI", 7, 8, 3) + b"ab")


def test_stream_frames_report_their_version() -> None:
    v2 = StreamDecoder()
    assert v2.feed(encode_frame(7, 8, b"xy")) == [Frame(7, 8, b"xy", Cipher.NONE, 2)]
    v1 = StreamDecoder(version=1)
    assert v1.feed(encode_frame_v1(7, 8, b"")) == [Frame(7, 8, b"", Cipher.NONE, 1)]
    with pytest.raises(UsageError, match=r"^protocol version must be 1 or 2, got 3$"):
        StreamDecoder(version=3)


def test_a_bad_stream_header_fails_as_soon_as_it_is_complete_and_for_good() -> None:
    decoder = StreamDecoder()
    header = struct.pack("!BBxxI", 2, 0, 3)  # payload_size 3 < the 4-byte message header
    assert decoder.feed(header[:7]) == []
    with pytest.raises(TruncatedFrame, match=r"^stream frame with payload_size 3 < 4$"):
        decoder.feed(header[7:])
    with pytest.raises(TruncatedFrame):  # the stream cannot resynchronise
        decoder.feed(encode_frame(7, 8, b""))


def test_stream_payload_limit_is_inclusive() -> None:
    decoder = StreamDecoder(max_payload=6)
    assert decoder.feed(encode_frame(7, 8, b"ab")) == [Frame(7, 8, b"ab", Cipher.NONE, 2)]
    with pytest.raises(LengthMismatch, match=r"^stream frame of 7 bytes exceeds the limit of 6$"):
        decoder.feed(encode_frame(7, 8, b"abc"))
