"""Message-level codec: protobuf messages <-> frames, with a channel's crypto state.

:class:`MessageCodec` is what a peer holds for one channel: the registry to name and parse
messages, and the channel's encryption (off, or a key and cipher that can change at run time).
Still no I/O; the transports in :mod:`wireformat.transport` feed it datagrams and stream chunks.
"""

from __future__ import annotations

from dataclasses import dataclass

from google.protobuf.message import DecodeError, EncodeError, Message

from wireformat.crypto import TEAM_CIPHER, Cipher, Decryptor, Encryptor
from wireformat.errors import FrameTooLarge, ProtocolError
from wireformat.frame import (
    FRAME_HEADER,
    MAX_DATAGRAM,
    MESSAGE_HEADER,
    MIN_DATAGRAM,
    PLAIN_HEADERS,
    Frame,
    decode_datagram,
    encode_frame,
)
from wireformat.registry import MessageRegistry, default_registry
from wireformat.validation import invalid_string_field


@dataclass(frozen=True, slots=True)
class CryptoSettings:
    """A channel's encryption: a key string and cipher, or ``None`` key for plaintext."""

    key: str | None = None
    cipher: Cipher = TEAM_CIPHER

    @property
    def enabled(self) -> bool:
        return bool(self.key) and self.cipher is not Cipher.NONE


class MessageCodec:
    """Encodes messages to v2 frames and decodes datagrams to messages for one channel."""

    def __init__(
        self,
        registry: MessageRegistry | None = None,
        crypto: CryptoSettings | None = None,
        counter_seed: int | None = None,
    ) -> None:
        self.registry = registry if registry is not None else default_registry()
        self._keys = self.registry.keys_by_class
        self._classes = self.registry.classes_by_key
        self._encryptor: Encryptor | None = None
        self._decryptor: Decryptor | None = None
        self.crypto = CryptoSettings()
        self.set_crypto(crypto or CryptoSettings(), counter_seed)

    def set_crypto(self, crypto: CryptoSettings, counter_seed: int | None = None) -> None:
        """Switch encryption on, off, or to a new key; a new encryptor draws a new IV seed."""
        self.crypto = crypto
        if crypto.enabled:
            assert crypto.key is not None
            self._encryptor = Encryptor(crypto.key, crypto.cipher, counter_seed)
            self._decryptor = Decryptor(crypto.key)
        else:
            self._encryptor = None
            self._decryptor = None

    def encode(self, message: Message, iv: bytes | None = None) -> bytes:
        """The frame for ``message`` in this channel's crypto mode."""
        key = self._keys.get(type(message))
        if key is None:
            (comp_id, msg_type), payload = self.registry.serialize(message)
            return encode_frame(comp_id, msg_type, payload, self._encryptor, iv)
        # Hot path for registered types: the key is known to fit, so pack directly.
        try:
            payload = message.SerializeToString()
        except EncodeError:
            self.registry.serialize(message)  # raises MissingRequiredFields with the details
            raise
        encryptor = self._encryptor
        if encryptor is None:
            return PLAIN_HEADERS.pack(2, 0, len(payload) + 4, key[0], key[1]) + payload
        body = encryptor.encrypt(MESSAGE_HEADER.pack(key[0], key[1]) + payload, iv)
        return FRAME_HEADER.pack(2, encryptor.cipher_id, len(body)) + body

    def encode_datagram(self, message: Message, iv: bytes | None = None) -> bytes:
        """Like :meth:`encode`, but refuses a datagram that receivers would truncate and lose."""
        data = self.encode(message, iv)
        if len(data) > MAX_DATAGRAM:
            raise FrameTooLarge(
                f"{message.DESCRIPTOR.full_name} makes a {len(data)}-byte datagram; "
                f"receivers accept at most {MAX_DATAGRAM} bytes"
            )
        return data

    def decode_frame(self, data: bytes) -> Frame:
        """The frame of one datagram, decrypted in this channel's mode (no type lookup)."""
        return decode_datagram(data, self._decryptor)

    def decode(self, data: bytes) -> Message:
        """The message of one datagram; raises only ProtocolError."""
        # Hot paths for well-formed frames; anything unusual falls through to the exact path at
        # the end, which raises the precise error.
        decryptor = self._decryptor
        if len(data) > MAX_DATAGRAM:
            pass  # the exact path below raises the error
        elif decryptor is None:
            if len(data) >= MIN_DATAGRAM and data[1] == 0:
                _version, _cipher, size, comp_id, msg_type = PLAIN_HEADERS.unpack_from(data)
                cls = self._classes.get((comp_id, msg_type))
                if cls is not None and size == len(data) - 8:
                    message = self._parse_fast(cls, data[12:])
                    if message is not None:
                        return message
        elif len(data) >= MIN_DATAGRAM and data[1] != 0:
            try:
                plaintext = decryptor.decrypt(data[1], data[8:])
            except ProtocolError:
                plaintext = b""
            if len(plaintext) >= 4:
                cls = self._classes.get(MESSAGE_HEADER.unpack_from(plaintext))
                if cls is not None:
                    message = self._parse_fast(cls, plaintext[4:])
                    if message is not None:
                        return message
        frame = decode_datagram(data, decryptor)
        return self.registry.parse(frame.comp_id, frame.msg_type, frame.payload)

    @staticmethod
    def _parse_fast(cls: type[Message], payload: bytes) -> Message | None:
        """The parsed message, or None when it is malformed (the slow path names the error)."""
        message = cls()
        try:
            message.ParseFromString(payload)
        except (DecodeError, ValueError, RecursionError):
            return None
        if not message.IsInitialized() or invalid_string_field(message) is not None:
            return None
        return message

    def decode_with_frame(self, data: bytes) -> tuple[Frame, Message]:
        """Frame and parsed message of one datagram (for tools that show how it arrived)."""
        frame = decode_datagram(data, self._decryptor)
        return frame, self.registry.parse(frame.comp_id, frame.msg_type, frame.payload)

    def parse(self, frame: Frame) -> Message:
        """The message of a frame (from a stream decoder, say); raises only ProtocolError."""
        return self.registry.parse(frame.comp_id, frame.msg_type, frame.payload)
