"""protobuf_comm frames: encoding, datagram decoding and incremental stream decoding.

Pure functions and a small state machine, no I/O (wire-spec sections 1-3)::

    frame (v2) = 02 | cipher | 00 00 | BE32 payload_size | body
    body       = BE16 comp_id | BE16 msg_type | protobuf               (plaintext)
               = [IV] | AES(PKCS7(BE16 comp_id | BE16 msg_type | protobuf))   (encrypted)
    frame (v1) = BE16 comp_id | BE16 msg_type | BE32 len(protobuf) | protobuf

Receivers are tolerant where the C++ ones are (version byte, reserved bytes and, on streams, the
cipher byte are ignored; the payload_size of an encrypted datagram is ignored) and strict where
the C++ quirks would deliver garbage or stale messages (those frames raise ProtocolError).
"""

from __future__ import annotations

import struct
from typing import NamedTuple

from wireformat.crypto import CIPHER_BY_ID, Cipher, Decryptor, Encryptor
from wireformat.errors import (
    CryptoModeMismatch,
    LengthMismatch,
    ProtocolError,
    TruncatedFrame,
    UsageError,
)

PROTOCOL_VERSION = 2
FRAME_HEADER_LEN = 8
MESSAGE_HEADER_LEN = 4
#: Receive buffer of every protobuf_comm UDP peer: longer datagrams are truncated and lost.
MAX_DATAGRAM = 1024
#: Default cap on one stream frame's payload: the C++ server has none (up to 4 GiB); we refuse
#: absurd sizes instead of allocating them. Raise it if a peer really sends larger frames.
DEFAULT_MAX_STREAM_PAYLOAD = 64 * 1024 * 1024

FRAME_HEADER = struct.Struct("!BBxxI")
PLAIN_HEADERS = struct.Struct("!BBxxIHH")  # frame header + message header in one go
MESSAGE_HEADER = struct.Struct("!HH")
_V1_HEADER = struct.Struct("!HHI")
MIN_DATAGRAM = FRAME_HEADER_LEN + MESSAGE_HEADER_LEN
_PLAIN = Cipher.NONE


class Frame(NamedTuple):
    """One decoded frame: the message key, the protobuf bytes, and how it arrived.

    A NamedTuple rather than a frozen dataclass: frames are made on the hot receive path and a
    tuple is five times cheaper to create.
    """

    comp_id: int
    msg_type: int
    payload: bytes
    cipher: Cipher = Cipher.NONE
    version: int = PROTOCOL_VERSION

    @property
    def key(self) -> tuple[int, int]:
        return self.comp_id, self.msg_type


def _check_key(comp_id: int, msg_type: int) -> None:
    if not (0 <= comp_id <= 0xFFFF and 0 <= msg_type <= 0xFFFF):
        raise UsageError(f"COMP_ID and MSG_TYPE must fit 16 bits, got {comp_id}:{msg_type}")


def encode_frame(
    comp_id: int,
    msg_type: int,
    payload: bytes,
    encryptor: Encryptor | None = None,
    iv: bytes | None = None,
) -> bytes:
    """A v2 frame, plaintext or encrypted with ``encryptor`` (reserved bytes sent as 00 00)."""
    _check_key(comp_id, msg_type)
    if encryptor is None:
        return (
            PLAIN_HEADERS.pack(
                PROTOCOL_VERSION, 0, MESSAGE_HEADER_LEN + len(payload), comp_id, msg_type
            )
            + payload
        )
    body = encryptor.encrypt(MESSAGE_HEADER.pack(comp_id, msg_type) + payload, iv)
    return FRAME_HEADER.pack(PROTOCOL_VERSION, encryptor.cipher, len(body)) + body


def encode_frame_v1(comp_id: int, msg_type: int, payload: bytes) -> bytes:
    """A legacy v1 frame; payload_size is the protobuf length (the C++ UDP peer's +4 bug is not
    copied)."""
    _check_key(comp_id, msg_type)
    return _V1_HEADER.pack(comp_id, msg_type, len(payload)) + payload


def decode_datagram(data: bytes, decryptor: Decryptor | None = None) -> Frame:
    """Decode one v2 datagram the way a correct protobuf_comm UDP peer does (wire-spec 3.5).

    ``decryptor`` is the peer's crypto state: None means encryption is off. Raises only
    :class:`ProtocolError` subclasses.
    """
    size = len(data)
    if size < MIN_DATAGRAM:
        raise TruncatedFrame(f"datagram of {size} bytes is shorter than the 12-byte minimum")
    if size > MAX_DATAGRAM:
        # A protobuf_comm peer reads into a 1024-byte buffer: it would see a truncated frame and
        # drop it. We drop it too, so that software tested against us fails as it would live.
        raise LengthMismatch(f"datagram of {size} bytes exceeds the {MAX_DATAGRAM}-byte limit")
    version, cipher_id, payload_size, comp_id, msg_type = PLAIN_HEADERS.unpack_from(data)
    if cipher_id == 0:
        if decryptor is not None:
            raise CryptoModeMismatch("received plaintext frame but encryption is enabled")
        if payload_size != size - FRAME_HEADER_LEN:
            raise LengthMismatch(
                f"payload_size {payload_size} but {size - FRAME_HEADER_LEN} bytes follow the header"
            )
        return Frame(comp_id, msg_type, bytes(data[MIN_DATAGRAM:]), _PLAIN, version)
    if decryptor is None:
        raise CryptoModeMismatch(
            f"received encrypted frame (cipher {cipher_id}) but encryption is disabled"
        )
    # The payload_size of an encrypted datagram is ignored, as by the C++ receiver.
    plaintext = decryptor.decrypt(cipher_id, bytes(data[FRAME_HEADER_LEN:]))
    if len(plaintext) < MESSAGE_HEADER_LEN:
        raise TruncatedFrame("decrypted body is shorter than the message header")
    comp_id, msg_type = MESSAGE_HEADER.unpack_from(plaintext)
    return Frame(
        comp_id, msg_type, plaintext[MESSAGE_HEADER_LEN:], CIPHER_BY_ID[cipher_id], version
    )


def decode_datagram_v1(data: bytes) -> Frame:
    """Decode one legacy v1 datagram (comp, type, protobuf length, protobuf)."""
    if len(data) < _V1_HEADER.size:
        raise TruncatedFrame(f"v1 datagram of {len(data)} bytes is shorter than its header")
    comp_id, msg_type, payload_size = _V1_HEADER.unpack_from(data)
    if payload_size != len(data) - _V1_HEADER.size:
        raise LengthMismatch(
            f"v1 payload_size {payload_size} but {len(data) - _V1_HEADER.size} bytes follow"
        )
    return Frame(comp_id, msg_type, bytes(data[_V1_HEADER.size :]), Cipher.NONE, 1)


class StreamDecoder:
    """Incremental decoder of a TCP byte stream of frames; accepts bytes in any chunking.

    ``feed`` returns every frame completed by the new bytes. Streams are never encrypted: the
    version and cipher bytes of v2 headers are ignored, as by the C++ server. A frame too short
    to hold a message header, or larger than ``max_payload``, raises :class:`ProtocolError`;
    after that the stream cannot be resynchronised and the connection should be closed.
    """

    def __init__(
        self, version: int = PROTOCOL_VERSION, max_payload: int = DEFAULT_MAX_STREAM_PAYLOAD
    ) -> None:
        if version not in (1, 2):
            raise UsageError(f"protocol version must be 1 or 2, got {version}")
        self.version = version
        self.max_payload = max_payload
        self._buffer = bytearray()
        self._failed: ProtocolError | None = None

    @property
    def buffered(self) -> int:
        """Bytes received that do not yet form a complete frame."""
        return len(self._buffer)

    @property
    def failed(self) -> ProtocolError | None:
        """The error that broke the stream, once a bad header was read (then nothing more
        is decoded)."""
        return self._failed

    def feed(self, data: bytes) -> list[Frame]:
        """Every frame completed by ``data``. A bad header raises :class:`ProtocolError`, unless
        complete frames came before it in ``data``: those are returned and :attr:`failed` is
        set, so that no good frame is lost; any later call raises."""
        if self._failed is not None:
            raise self._failed
        self._buffer += data
        frames: list[Frame] = []
        try:
            while True:
                frame = self._next_frame()
                if frame is None:
                    return frames
                frames.append(frame)
        except ProtocolError as exc:
            self._failed = exc
            if frames:
                return frames
            raise

    def _next_frame(self) -> Frame | None:
        buf = self._buffer
        if self.version == 2:
            if len(buf) < FRAME_HEADER_LEN:
                return None
            version, _cipher, payload_size = FRAME_HEADER.unpack_from(buf)
            if payload_size < MESSAGE_HEADER_LEN:
                raise TruncatedFrame(f"stream frame with payload_size {payload_size} < 4")
            self._check_size(payload_size)
            end = FRAME_HEADER_LEN + payload_size
            if len(buf) < end:
                return None
            comp_id, msg_type = MESSAGE_HEADER.unpack_from(buf, FRAME_HEADER_LEN)
            payload = bytes(buf[MIN_DATAGRAM:end])
        else:
            if len(buf) < _V1_HEADER.size:
                return None
            comp_id, msg_type, payload_size = _V1_HEADER.unpack_from(buf)
            self._check_size(payload_size)
            end = _V1_HEADER.size + payload_size
            if len(buf) < end:
                return None
            version = 1
            payload = bytes(buf[_V1_HEADER.size : end])
        del buf[:end]
        return Frame(comp_id, msg_type, payload, Cipher.NONE, version)

    def _check_size(self, payload_size: int) -> None:
        if payload_size > self.max_payload:
            raise LengthMismatch(
                f"stream frame of {payload_size} bytes exceeds the limit of {self.max_payload}"
            )
