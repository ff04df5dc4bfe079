"""The exceptions of the wire layer.

Two families, as in h11: ``ProtocolError`` means a *peer* sent something we cannot accept (the
receiver logs it, counts it and carries on); ``UsageError`` means *our own* caller asked for
something the wire cannot carry (a bug or bad input on this side). Decoders only ever raise
``ProtocolError``; encoders only ever raise ``UsageError``.
"""

from __future__ import annotations


class WireError(Exception):
    """Base class of every error raised by :mod:`wireformat`."""


class ProtocolError(WireError):
    """Bytes received from a peer cannot be accepted."""


class TruncatedFrame(ProtocolError):
    """A datagram or stream ended before a complete frame was read."""


class LengthMismatch(ProtocolError):
    """The frame header's payload_size disagrees with the bytes that arrived."""


class CryptoModeMismatch(ProtocolError):
    """Plaintext arrived where encryption is on, or ciphertext where it is off."""


class DecryptionError(ProtocolError):
    """Unknown cipher id, a body that is not a whole number of blocks, or bad PKCS#7 padding."""


class AuthRefused(ProtocolError):
    """A team-link peer failed the handshake (no key, a wrong key, a replayed answer) or sent a
    frame that is not sealed for this connection (plaintext, forged, replayed, out of order)."""


class ResourceLimit(ProtocolError):
    """A peer holds more than its share: an unfinished frame for too long, too many bytes of
    unfinished frames, or one connection too many."""


class UnknownMessageType(ProtocolError):
    """No message type is registered for the frame's (COMP_ID, MSG_TYPE)."""

    def __init__(self, comp_id: int, msg_type: int) -> None:
        super().__init__(f"message type {comp_id}:{msg_type} not registered")
        self.comp_id = comp_id
        self.msg_type = msg_type


class MessageParseError(ProtocolError):
    """The protobuf bytes do not parse, or a required field is missing."""

    def __init__(self, comp_id: int, msg_type: int, reason: str) -> None:
        super().__init__(f"message {comp_id}:{msg_type} rejected: {reason}")
        self.comp_id = comp_id
        self.msg_type = msg_type


class InvalidString(MessageParseError):
    """A string field holds bytes that are not valid UTF-8."""


class UsageError(WireError):
    """The caller asked for something the wire format cannot express."""


class NotRoutable(UsageError):
    """The message type has no CompType enum, so it cannot be sent on its own."""


class MissingRequiredFields(UsageError):
    """A message to be sent lacks required fields; a C++ peer would drop it."""


class FrameTooLarge(UsageError):
    """A datagram would exceed the receivers' 1024-byte buffer and be lost."""


class UnknownCipher(UsageError):
    """A cipher name or id that protobuf_comm does not know."""
