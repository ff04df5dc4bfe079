"""TCP stream server and client of protobuf_comm (wire-spec section 4.1), on asyncio.

Frames go back to back on the stream, always v2 plaintext. A frame whose type is unknown or
whose protobuf does not parse is reported and skipped, and the connection stays open; a broken
frame header (payload_size < 4, or absurdly large) cannot be resynchronised, so that connection
is closed. Neither side ever dies on what a peer sends.
"""

from __future__ import annotations

import asyncio
import contextlib
import ipaddress
import logging
import socket
from collections.abc import Awaitable, Callable, Iterator
from dataclasses import dataclass
from typing import cast

from google.protobuf.message import Message

from wireformat.codec import MessageCodec
from wireformat.errors import ProtocolError, UsageError
from wireformat.frame import DEFAULT_MAX_STREAM_PAYLOAD, StreamDecoder
from wireformat.registry import MessageRegistry
from wireformat.transport.common import (
    Address,
    ErrorHandler,
    Received,
    TransportStats,
    format_address,
    log_protocol_error,
)

logger = logging.getLogger("wireformat.transport")

#: A connection whose unsent output exceeds this is too slow to keep up and is dropped.
MAX_WRITE_BUFFER = 16 * 1024 * 1024


class NotConnected(UsageError):
    """The client has no connection to send on right now."""


class StreamConnection(asyncio.Protocol):
    """One TCP connection carrying frames; used by both the server and the client."""

    def __init__(
        self,
        codec: MessageCodec,
        stats: TransportStats,
        on_message: Callable[[StreamConnection, Received], None],
        on_error: Callable[[StreamConnection, ProtocolError], None],
        on_open: Callable[[StreamConnection], None],
        on_close: Callable[[StreamConnection, str], None],
        max_payload: int = DEFAULT_MAX_STREAM_PAYLOAD,
    ) -> None:
        self.codec = codec
        self.stats = stats
        self.peer: Address = ("?", 0)
        self._on_message = on_message
        self._on_error = on_error
        self._on_open = on_open
        self._on_close = on_close
        self._decoder = StreamDecoder(max_payload=max_payload)
        self._transport: asyncio.Transport | None = None
        self.closed = asyncio.get_running_loop().create_future()

    @property
    def is_open(self) -> bool:
        return self._transport is not None and not self._transport.is_closing()

    def send(self, message: Message) -> None:
        """Queue one message (connections write in FIFO order)."""
        if not self.is_open:
            raise NotConnected(f"connection to {format_address(self.peer)} is closed")
        assert self._transport is not None
        self._transport.write(self.codec.encode(message))
        self.stats.sent += 1
        if self._transport.get_write_buffer_size() > MAX_WRITE_BUFFER:
            logger.warning("dropping %s: it does not read its data", format_address(self.peer))
            self._transport.abort()

    def close(self) -> None:
        if self._transport is not None:
            self._transport.close()

    # -- asyncio protocol ------------------------------------------------------------------
    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        # uvloop's transports do not subclass asyncio.Transport, so cast instead of checking.
        self._transport = cast(asyncio.Transport, transport)
        self.peer = self._transport.get_extra_info("peername") or ("?", 0)
        sock = self._transport.get_extra_info("socket")
        if sock is not None:
            with contextlib.suppress(OSError):
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._on_open(self)

    def data_received(self, data: bytes) -> None:
        try:
            frames = self._decoder.feed(data)
        except ProtocolError as error:
            self.stats.count_error(error)
            self._on_error(self, error)
            assert self._transport is not None
            self._transport.abort()  # the stream cannot be resynchronised
            return
        for frame in frames:
            try:
                message = self.codec.parse(frame)
            except ProtocolError as error:
                self.stats.count_error(error)
                self._on_error(self, error)
                continue
            self.stats.received += 1
            self._on_message(self, Received(message, self.peer))

    def eof_received(self) -> bool | None:
        return None  # close our side too

    def connection_lost(self, exc: Exception | None) -> None:
        self._transport = None
        reason = "end of file" if exc is None else str(exc) or type(exc).__name__
        if self._decoder.buffered:
            reason += f" ({self._decoder.buffered} bytes of an unfinished frame discarded)"
        if not self.closed.done():
            self.closed.set_result(reason)
        self._on_close(self, reason)


def _listen_socket(host: str, port: int) -> socket.socket:
    """A listening socket like the referee box's: IPv6 dual-stack for '::', with SO_REUSEADDR."""
    try:
        family = socket.AF_INET6 if ipaddress.ip_address(host).version == 6 else socket.AF_INET
    except ValueError:  # a host name: resolve it
        family = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0][0]
    if family == socket.AF_INET6 and not socket.has_ipv6:
        family, host = socket.AF_INET, "0.0.0.0"
    sock = socket.socket(family, socket.SOCK_STREAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        if family == socket.AF_INET6:
            sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 0)
        sock.bind((host, port))
        sock.listen(64)
        sock.setblocking(False)
    except OSError:
        sock.close()
        raise
    return sock


class StreamServer:
    """A protobuf_comm stream server (the referee box's TCP port 4444 side).

    Callbacks: ``on_connect(connection)``, ``on_message(connection, received)``,
    ``on_disconnect(connection, reason)``, ``on_error(error, peer)``. A client that sends garbage
    or vanishes mid-frame costs only its own connection.
    """

    def __init__(
        self,
        port: int = 4444,
        host: str = "::",
        *,
        on_message: Callable[[StreamConnection, Received], None],
        on_connect: Callable[[StreamConnection], None] | None = None,
        on_disconnect: Callable[[StreamConnection, str], None] | None = None,
        on_error: ErrorHandler = log_protocol_error,
        registry: MessageRegistry | None = None,
        max_payload: int = DEFAULT_MAX_STREAM_PAYLOAD,
    ) -> None:
        self.host = host
        self.port = port
        self.codec = MessageCodec(registry)
        self.stats = TransportStats()
        self.connections: set[StreamConnection] = set()
        self._on_message = on_message
        self._on_connect = on_connect
        self._on_disconnect = on_disconnect
        self._on_error = on_error
        self._max_payload = max_payload
        self._server: asyncio.Server | None = None

    async def start(self) -> None:
        if self._server is not None:
            raise UsageError("server already started")
        sock = _listen_socket(self.host, self.port)
        self.port = sock.getsockname()[1]
        loop = asyncio.get_running_loop()
        self._server = await loop.create_server(self._make_connection, sock=sock)

    def _make_connection(self) -> StreamConnection:
        return StreamConnection(
            self.codec,
            self.stats,
            self._on_message,
            lambda conn, error: self._on_error(error, conn.peer),
            self._opened,
            self._closed,
            self._max_payload,
        )

    def _opened(self, conn: StreamConnection) -> None:
        self.connections.add(conn)
        if self._on_connect is not None:
            self._on_connect(conn)

    def _closed(self, conn: StreamConnection, reason: str) -> None:
        self.connections.discard(conn)
        if self._on_disconnect is not None:
            self._on_disconnect(conn, reason)

    def broadcast(self, message: Message) -> None:
        """Send one message to every connected client (encoded once)."""
        for conn in list(self.connections):
            if conn.is_open:
                conn.send(message)

    async def close(self) -> None:
        if self._server is None:
            return
        self._server.close()
        for conn in list(self.connections):
            conn.close()
        await self._server.wait_closed()
        self._server = None

    async def __aenter__(self) -> StreamServer:
        await self.start()
        return self

    async def __aexit__(self, *exc_info: object) -> None:
        await self.close()


@dataclass(frozen=True)
class Backoff:
    """Capped exponential backoff between reconnection attempts (seconds)."""

    initial: float = 0.1
    maximum: float = 5.0
    factor: float = 2.0

    def delays(self) -> Iterator[float]:
        delay = self.initial
        while True:
            yield delay
            delay = min(self.maximum, delay * self.factor)


class StreamClient:
    """A protobuf_comm stream client that reconnects by itself (capped exponential backoff).

    Callbacks: ``on_message(received)``, ``on_connect()``, ``on_disconnect(reason)``,
    ``on_error(error, peer)``. ``sleep`` is the clock's sleep, injectable for tests.
    """

    def __init__(
        self,
        host: str,
        port: int = 4444,
        *,
        on_message: Callable[[Received], None],
        on_connect: Callable[[], None] | None = None,
        on_disconnect: Callable[[str], None] | None = None,
        on_error: ErrorHandler = log_protocol_error,
        registry: MessageRegistry | None = None,
        reconnect: bool = True,
        backoff: Backoff = Backoff(),
        sleep: Callable[[float], Awaitable[None]] = asyncio.sleep,
        max_payload: int = DEFAULT_MAX_STREAM_PAYLOAD,
    ) -> None:
        self.host = host
        self.port = port
        self.codec = MessageCodec(registry)
        self.stats = TransportStats()
        self.reconnect = reconnect
        self.backoff = backoff
        self.attempts = 0
        self.last_error: str | None = None
        self._on_message = on_message
        self._on_connect = on_connect
        self._on_disconnect = on_disconnect
        self._on_error = on_error
        self._sleep = sleep
        self._max_payload = max_payload
        self._conn: StreamConnection | None = None
        self._task: asyncio.Task[None] | None = None
        self._connected = asyncio.Event()

    @property
    def connected(self) -> bool:
        return self._conn is not None and self._conn.is_open

    def send(self, message: Message) -> None:
        """Send one message; raises NotConnected while there is no connection."""
        if self._conn is None or not self._conn.is_open:
            raise NotConnected(f"not connected to {self.host}:{self.port}")
        self._conn.send(message)

    async def start(self) -> None:
        """Start connecting in the background; returns at once."""
        if self._task is not None:
            raise UsageError("client already started")
        self._task = asyncio.get_running_loop().create_task(self._run())

    async def wait_connected(self, timeout: float | None = None) -> None:
        """Wait until a connection is up (raises TimeoutError after ``timeout`` seconds)."""
        await asyncio.wait_for(self._connected.wait(), timeout)

    async def close(self) -> None:
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
            self._task = None
        if self._conn is not None:
            self._conn.close()
            with contextlib.suppress(asyncio.CancelledError):
                await self._conn.closed
            self._conn = None

    async def __aenter__(self) -> StreamClient:
        await self.start()
        return self

    async def __aexit__(self, *exc_info: object) -> None:
        await self.close()

    async def _run(self) -> None:
        loop = asyncio.get_running_loop()
        delays = self.backoff.delays()
        while True:
            self.attempts += 1
            conn = StreamConnection(
                self.codec,
                self.stats,
                lambda _c, received: self._on_message(received),
                lambda c, error: self._on_error(error, c.peer),
                lambda _c: None,
                lambda _c, _r: None,
                self._max_payload,
            )
            try:
                await loop.create_connection(lambda c=conn: c, self.host, self.port)  # type: ignore[misc]
            except OSError as exc:
                self.last_error = str(exc) or type(exc).__name__
            else:
                self._conn = conn
                self._connected.set()
                delays = self.backoff.delays()  # a working connection resets the backoff
                if self._on_connect is not None:
                    self._on_connect()
                reason = await conn.closed
                self._connected.clear()
                self._conn = None
                self.last_error = reason
                if self._on_disconnect is not None:
                    self._on_disconnect(reason)
            if not self.reconnect:
                return
            await self._sleep(next(delays))
