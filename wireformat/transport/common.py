"""What the transports hand to their users, and how they count and report trouble."""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

from google.protobuf.message import Message

from wireformat.crypto import Cipher
from wireformat.errors import ProtocolError

logger = logging.getLogger("wireformat.transport")

Address = tuple[Any, ...]  # (host, port) for IPv4, (host, port, flowinfo, scope) for IPv6


class Received(NamedTuple):
    """One message as it arrived: the message, who sent it, and whether it was encrypted."""

    message: Message
    source: Address
    cipher: Cipher = Cipher.NONE


@dataclass
class TransportStats:
    """Counters a transport keeps so that bad peers are visible without crashing anything."""

    received: int = 0
    sent: int = 0
    errors: Counter[str] = field(default_factory=Counter)

    def count_error(self, error: Exception) -> None:
        self.errors[type(error).__name__] += 1


ErrorHandler = Callable[[ProtocolError, Address], None]


def log_protocol_error(error: ProtocolError, source: Address) -> None:
    """Default error handler: log the peer and the error, then carry on."""
    logger.warning(
        "dropped frame from %s: %s",
        format_address(source),
        error,
        extra={"peer": format_address(source), "error": type(error).__name__},
    )


def format_address(address: Address) -> str:
    host, port = address[0], address[1]
    return f"[{host}]:{port}" if ":" in str(host) else f"{host}:{port}"
