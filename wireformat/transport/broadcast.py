"""The UDP broadcast peer of protobuf_comm (wire-spec section 4.2), on asyncio.

One socket bound to ``0.0.0.0:recv_port`` with SO_REUSEADDR and SO_BROADCAST sends to
``host:send_port`` from that same socket, so every datagram's source port is our recv_port:
that is how the own-message filter (and the referee box's) tells senders apart. One frame per
datagram; receivers read at most 1024 bytes, so a larger datagram is refused before sending.
"""

from __future__ import annotations

import asyncio
import contextlib
import fcntl
import socket
import struct
from collections.abc import Callable
from typing import cast

from google.protobuf.message import Message

from wireformat.codec import CryptoSettings, MessageCodec
from wireformat.crypto import CIPHER_BY_ID
from wireformat.errors import ProtocolError, UsageError
from wireformat.frame import decode_datagram_v1, encode_frame_v1
from wireformat.registry import MessageRegistry
from wireformat.transport import report
from wireformat.transport.common import (
    Address,
    ErrorHandler,
    Received,
    TransportStats,
    log_protocol_error,
    run_handler,
)

_SIOCGIFADDR = 0x8915


def local_ipv4_addresses() -> frozenset[str]:
    """Every IPv4 address of this host's interfaces (for the own-message filter)."""
    addresses = {"127.0.0.1"}
    with contextlib.suppress(OSError), socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        for _index, name in socket.if_nameindex():
            request = struct.pack("256s", name.encode()[:15])
            try:
                reply = fcntl.ioctl(sock.fileno(), _SIOCGIFADDR, request)
            except OSError:  # interface without an IPv4 address
                continue
            addresses.add(socket.inet_ntoa(reply[20:24]))
    with contextlib.suppress(OSError):
        for info in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET):
            addresses.add(str(info[4][0]))
    return frozenset(addresses)


class BroadcastPeer(asyncio.DatagramProtocol):
    """A protobuf_comm broadcast peer: send and receive framed messages on one UDP channel.

    ``recv_port`` defaults to ``send_port`` (same-port mode, as on a real field); on one host use
    local mode with the referee box's pair mirrored. ``crypto`` can be changed at run time with
    :meth:`set_crypto`. ``on_message`` gets every accepted message; ``on_error`` every dropped
    datagram (default: log it). Datagrams from our own (address, recv_port) are dropped silently
    unless ``filter_self`` is false.
    """

    def __init__(
        self,
        host: str,
        send_port: int,
        recv_port: int | None = None,
        *,
        on_message: Callable[[Received], None],
        on_error: ErrorHandler = log_protocol_error,
        registry: MessageRegistry | None = None,
        crypto: CryptoSettings | None = None,
        filter_self: bool = True,
        version: int = 2,
        bind_host: str = "0.0.0.0",
    ) -> None:
        if version not in (1, 2):
            raise UsageError(f"protocol version must be 1 or 2, got {version}")
        if version == 1 and crypto is not None and crypto.enabled:
            raise UsageError("protocol version 1 has no encryption")
        self.host = host
        self.send_port = send_port
        self.recv_port = send_port if recv_port is None else recv_port
        self.bind_host = bind_host
        self.filter_self = filter_self
        self.version = version
        self.on_message = on_message
        self.on_error = on_error
        self.codec = MessageCodec(registry, crypto)
        self.stats = TransportStats()
        self._own: frozenset[tuple[str, int]] = frozenset()
        self._transport: asyncio.DatagramTransport | None = None
        self._sock: socket.socket | None = None

    # -- lifecycle -------------------------------------------------------------------------
    async def start(self) -> None:
        """Bind the socket and start receiving."""
        if self._transport is not None:
            raise UsageError("peer already started")
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
            sock.bind((self.bind_host, self.recv_port))
            sock.setblocking(False)
        except OSError:
            sock.close()
            raise
        self.recv_port = sock.getsockname()[1]  # the real port when 0 was asked for
        self._own = frozenset((addr, self.recv_port) for addr in local_ipv4_addresses())
        loop = asyncio.get_running_loop()
        await loop.create_datagram_endpoint(lambda: self, sock=sock)
        self._sock = sock
        report.register(self.label, self.stats)

    @property
    def label(self) -> str:
        """How the transport stats name this socket: ``udp:RECV_PORT``."""
        return f"udp:{self.recv_port}"

    def close(self) -> None:
        if self._transport is not None:
            self._transport.close()
            self._transport = None
        if self._sock is not None:
            report.unregister(self.label, self.stats)
        self._sock = None

    def drain(self, limit: int = 1000) -> int:
        """Take in now every datagram already waiting in the socket (at most ``limit``), as if
        the event loop had delivered them; returns how many. The event loop hands a datagram
        socket one datagram per round, so without this two datagrams that arrived before a
        message on another socket may be handled one before and one after it."""
        if self._sock is None or self._transport is None:
            return 0
        taken = 0
        while taken < limit:
            try:
                data, addr = self._sock.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                break
            except OSError as exc:  # e.g. ICMP port unreachable reported on this socket
                self.error_received(exc)
                break
            taken += 1
            self.datagram_received(data, addr)
        return taken

    async def __aenter__(self) -> BroadcastPeer:
        await self.start()
        return self

    async def __aexit__(self, *exc_info: object) -> None:
        self.close()

    @property
    def crypto(self) -> CryptoSettings:
        return self.codec.crypto

    def set_crypto(self, crypto: CryptoSettings | None) -> None:
        """Switch encryption on (key and cipher), off (None or empty key), or re-key it."""
        if self.version == 1 and crypto is not None and crypto.enabled:
            raise UsageError("protocol version 1 has no encryption")
        self.codec.set_crypto(crypto or CryptoSettings())

    # -- sending ---------------------------------------------------------------------------
    def send(self, message: Message, *, to: tuple[str, int] | None = None) -> None:
        """Send one message to the channel (or to ``to``); refuses a datagram over 1024 bytes."""
        if self._transport is None:
            raise UsageError("peer not started")
        if self.version == 1:
            (comp_id, msg_type), payload = self.codec.registry.serialize(message)
            data = encode_frame_v1(comp_id, msg_type, payload)
        else:
            data = self.codec.encode_datagram(message)
        self._transport.sendto(data, to or (self.host, self.send_port))
        self.stats.sent += 1

    # -- asyncio protocol ------------------------------------------------------------------
    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        # uvloop's transports do not subclass asyncio's, so cast instead of checking.
        self._transport = cast(asyncio.DatagramTransport, transport)

    def datagram_received(self, data: bytes, addr: Address) -> None:
        if self.filter_self and (addr[0], addr[1]) in self._own:
            self.stats.own += 1
            return
        try:
            if self.version == 2:
                message = self.codec.decode(data)
            else:
                frame = decode_datagram_v1(data)
                message = self.codec.parse(frame)
        except ProtocolError as error:
            self.stats.count_error(error)
            self.on_error(error, addr)
            return
        self.stats.received += 1
        cipher = CIPHER_BY_ID[data[1]] if self.version == 2 and data[1] else CIPHER_BY_ID[0]
        received = Received(message, addr, cipher)
        run_handler(lambda: self.on_message(received), received, self.stats)

    def error_received(self, exc: Exception) -> None:
        # ICMP port unreachable and the like: nothing to do for a broadcast peer.
        self.stats.errors[type(exc).__name__] += 1


__all__ = ["BroadcastPeer", "local_ipv4_addresses"]
