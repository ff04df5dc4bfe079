"""What the transports hand to their users, and how they count and report trouble."""

from __future__ import annotations

import logging
import traceback
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

from google.protobuf.message import Message

from wireformat.crypto import Cipher
from wireformat.errors import ProtocolError
from wireformat.transport.throttle import RateLimitedWarnings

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
    own: int = 0  # our own broadcasts heard back and not delivered (BroadcastPeer.filter_self)
    connections: int = 0  # connections accepted (stream servers)
    errors: Counter[str] = field(default_factory=Counter)

    def count_error(self, error: Exception) -> None:
        self.errors[type(error).__name__] += 1

    @property
    def dropped(self) -> int:
        """Everything refused: bad frames, broken streams, refused connections, failed handlers."""
        return sum(self.errors.values())

    def as_dict(self) -> dict[str, Any]:
        """The counters as plain JSON values (for the ``transport stats`` log lines)."""
        return {
            "received": self.received,
            "sent": self.sent,
            "own": self.own,
            "connections": self.connections,
            "dropped": self.dropped,
            "errors": dict(sorted(self.errors.items())),
        }


ErrorHandler = Callable[[ProtocolError, Address], None]


def _stdlib_warning(event: str, fields: dict[str, Any]) -> None:
    details = " ".join(f"{k}={v}" for k, v in fields.items())
    logger.warning("%s: %s", event, details, extra={"rcll_event": event, "rcll_fields": fields})


#: The default handler's rate limit (first lines per peer in full, then a count every 5 s).
default_warnings = RateLimitedWarnings(_stdlib_warning)


def log_protocol_error(error: ProtocolError, source: Address) -> None:
    """Default error handler: log the peer and the error (rate-limited per peer), carry on."""
    default_warnings.warn(
        format_address(source), "dropped frame", error=str(error), kind=type(error).__name__
    )


#: Handler failures (a bug that a peer's input reached), rate-limited like bad frames.
handler_failures = RateLimitedWarnings(
    lambda event, fields: logger.error(
        "%s: %s", event, fields, extra={"rcll_event": event, "rcll_fields": fields}
    )
)


def run_handler(handler: Callable[[], None], received: Received, stats: TransportStats) -> None:
    """Call a message handler so that nothing it raises reaches the transport: a failure is
    counted (``HandlerError``) and logged with the peer and the message type, and the service
    goes on with its other clients, timers and loops."""
    try:
        handler()
    except Exception as exc:  # one peer's input must not stop the service
        stats.errors["HandlerError"] += 1
        handler_failures.warn(
            format_address(received.source),
            "message handler failed",
            type=received.message.DESCRIPTOR.full_name,
            error=f"{type(exc).__name__}: {exc}",
            traceback=traceback.format_exc(limit=8),
        )


def format_address(address: Address) -> str:
    host, port = address[0], address[1]
    return f"[{host}]:{port}" if ":" in str(host) else f"{host}:{port}"
