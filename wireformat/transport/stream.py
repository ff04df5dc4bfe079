"""TCP stream server and client of protobuf_comm (wire-spec section 4.1), on asyncio.

Frames go back to back on the stream, v2 plaintext; or, with a ``TeamLinkSession`` per
connection (the team link, ``session_factory``), sealed after a handshake
(:mod:`wireformat.team_auth`): a peer that fails it is counted (``AuthRefused``) and cut. A
frame whose type is unknown or whose protobuf does not parse is reported and skipped, and the
connection stays open; a broken frame header (payload_size < 4, or absurdly large) cannot be
resynchronised, so that connection is closed, after every complete frame that came before the
bad header was delivered. Neither side ever dies on what a peer sends: a message handler that
raises is logged and counted, and a peer is bounded in what it can hold (:class:`StreamLimits`:
a started frame's time to arrive, the bytes of unfinished frames per server, connections per
server).
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import ipaddress
import logging
import socket
from collections.abc import Awaitable, Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import cast

from google.protobuf.message import Message

from wireformat.codec import MessageCodec
from wireformat.errors import AuthRefused, ProtocolError, ResourceLimit, UsageError
from wireformat.frame import DEFAULT_MAX_STREAM_PAYLOAD, StreamDecoder
from wireformat.registry import MessageRegistry
from wireformat.team_auth import TeamLinkSession
from wireformat.transport import report
from wireformat.transport.common import (
    Address,
    ErrorHandler,
    Received,
    TransportStats,
    format_address,
    log_protocol_error,
    run_handler,
)

logger = logging.getLogger("wireformat.transport")

#: A connection whose unsent output exceeds this is too slow to keep up and is dropped.
MAX_WRITE_BUFFER = 16 * 1024 * 1024
#: Seconds a closing connection may take to hand its unsent output to a peer that does not
#: read; then it is cut (a close must not wait forever on a stalled peer).
CLOSE_GRACE = 0.5
#: Wall seconds a sealed connection may take to finish its handshake before it is cut.
HANDSHAKE_TIMEOUT = 5.0
#: Makes one connection's team-link session (a new nonce per connection).
SessionFactory = Callable[[], TeamLinkSession]


@dataclass(frozen=True)
class StreamLimits:
    """What one peer may hold of a service's resources before it is dropped.

    ``partial_frame_timeout``: seconds a started frame may take to arrive in full (wall time: a
    liveness bound, never part of a result); ``max_partial_bytes``: bytes of unfinished frames
    held over all of a server's connections; ``max_connections``: connections a server accepts
    at once (more are closed at once); ``max_payload``: the largest frame accepted.
    """

    partial_frame_timeout: float = 10.0
    max_partial_bytes: int = 64 * 1024 * 1024
    max_connections: int = 128
    max_payload: int = DEFAULT_MAX_STREAM_PAYLOAD

    def __post_init__(self) -> None:
        if not (self.partial_frame_timeout > 0 and self.max_partial_bytes > 0):
            raise UsageError("partial_frame_timeout and max_partial_bytes must be positive")
        if self.max_connections < 1 or self.max_payload < 4:
            raise UsageError("max_connections must be >= 1 and max_payload >= 4")


class PartialBudget:
    """Bytes of unfinished frames held by a group of connections, against one cap."""

    def __init__(self, cap: int) -> None:
        self.cap = cap
        self.held = 0

    def change(self, delta: int) -> bool:
        """Account for ``delta`` more bytes held; False when that goes over the cap."""
        self.held += delta
        return self.held <= self.cap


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
        on_open: Callable[[StreamConnection], bool],
        on_close: Callable[[StreamConnection, str], None],
        limits: StreamLimits = StreamLimits(),
        budget: PartialBudget | None = None,
        session: TeamLinkSession | None = None,
    ) -> None:
        self.codec = codec
        self.stats = stats
        self.peer: Address = ("?", 0)
        self.limits = limits
        self._on_message = on_message
        self._on_error = on_error
        self._on_open = on_open
        self._on_close = on_close
        self.session = session
        self._decoder: StreamDecoder | TeamLinkSession = (
            StreamDecoder(max_payload=limits.max_payload) if session is None else session
        )
        self._handshake_timer: asyncio.TimerHandle | None = None
        self._budget = budget if budget is not None else PartialBudget(limits.max_partial_bytes)
        self._held = 0  # what this connection counts against the budget
        self._stall_timer: asyncio.TimerHandle | None = None
        self._failed = False  # dropped for a counted error: a discarded rest is not counted again
        self._transport: asyncio.Transport | None = None
        self._loop = asyncio.get_running_loop()
        self.closed = self._loop.create_future()

    @property
    def is_open(self) -> bool:
        return self._transport is not None and not self._transport.is_closing()

    def send(self, message: Message) -> None:
        """Queue one message (connections write in FIFO order)."""
        self.send_all((message,))

    def send_all(self, messages: Sequence[Message]) -> None:
        """Queue several messages in order with one write (one system call and, for the peer,
        usually one read instead of one per message). Encodes them all first: a message that
        cannot be encoded raises before any of them is written."""
        if not messages:
            return
        if not self.is_open:
            raise NotConnected(f"connection to {format_address(self.peer)} is closed")
        assert self._transport is not None
        encode = self.codec.encode
        if self.session is not None:
            data = self.session.seal([encode(m) for m in messages])
        elif len(messages) == 1:
            data = encode(messages[0])
        else:
            data = b"".join(map(encode, messages))
        if data:  # a session holds frames back until its handshake is done
            self._transport.write(data)
        self.stats.sent += len(messages)
        if self._transport.get_write_buffer_size() > MAX_WRITE_BUFFER:
            peer = format_address(self.peer)
            logger.warning(
                "dropping %s: it does not read its data",
                peer,
                extra={
                    "rcll_event": "dropping a peer that does not read",
                    "rcll_fields": {
                        "peer": peer,
                        "unsent": self._transport.get_write_buffer_size(),
                    },
                },
            )
            self._transport.abort()

    def close(self) -> None:
        """Close once the unsent output is written (see ``close_within`` for a bound)."""
        if self._transport is not None:
            self._transport.close()

    def abort(self) -> None:
        """Close at once; unsent output is discarded."""
        if self._transport is not None:
            self._transport.abort()

    async def close_within(self, grace: float = CLOSE_GRACE) -> None:
        """Close, and cut the connection if its unsent output is not written within ``grace``
        seconds (a peer that does not read); returns once it is closed."""
        if self._transport is None and not self.closed.done():
            return  # never connected
        self.close()
        try:
            await asyncio.wait_for(asyncio.shield(self.closed), grace)
        except TimeoutError:
            self.abort()
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(asyncio.shield(self.closed), grace)

    # -- asyncio protocol ------------------------------------------------------------------
    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        # uvloop's transports do not subclass asyncio.Transport, so cast instead of checking.
        self._transport = cast(asyncio.Transport, transport)
        self.peer = self._transport.get_extra_info("peername") or ("?", 0)
        sock = self._transport.get_extra_info("socket")
        if sock is not None:
            with contextlib.suppress(OSError):
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        if not self._on_open(self):
            self._transport.abort()
        elif self.session is not None:
            opening = self.session.opening()
            if opening:
                self._transport.write(opening)
            self._handshake_timer = self._loop.call_later(HANDSHAKE_TIMEOUT, self._no_handshake)

    def _no_handshake(self) -> None:
        self._handshake_timer = None
        if self.session is not None and not self.session.established:
            self._fail(AuthRefused(f"no handshake within {HANDSHAKE_TIMEOUT:g} s"))

    def data_received(self, data: bytes) -> None:
        before = self._decoder.buffered
        try:
            frames = self._decoder.feed(data)
        except ProtocolError as error:
            self._fail(error)
            return
        if self.session is not None and self._transport is not None:
            out = self.session.take_output()  # the handshake's answer and what waited for it
            if out:
                self._transport.write(out)
        for frame in frames:
            if self._transport is None:
                return  # a handler closed the connection
            try:
                message = self.codec.parse(frame)
            except ProtocolError as error:
                self.stats.count_error(error)
                self._on_error(self, error)
                continue
            self.stats.received += 1
            received = Received(message, self.peer)
            run_handler(functools.partial(self._on_message, self, received), received, self.stats)
        failed = self._decoder.failed
        if failed is not None:  # good frames before a bad header were delivered above
            self._fail(failed)
            return
        self._account(started_new=bool(frames) or before == 0)

    def _fail(self, error: ProtocolError) -> None:
        """A broken header: the stream cannot be resynchronised, so the connection goes."""
        self._failed = True
        self.stats.count_error(error)
        self._on_error(self, error)
        self._abort()

    def _account(self, started_new: bool) -> None:
        """Charge this connection's unfinished frame to the budget and time it."""
        held = self._decoder.buffered
        within = self._budget.change(held - self._held)
        self._held = held
        if not within:
            self._fail(
                ResourceLimit(f"unfinished frames over {self._budget.cap} bytes across connections")
            )
            return
        if held == 0:
            self._cancel_stall_timer()
        elif started_new or self._stall_timer is None:
            self._cancel_stall_timer()
            self._stall_timer = self._loop.call_later(
                self.limits.partial_frame_timeout, self._stalled
            )

    def _stalled(self) -> None:
        self._stall_timer = None
        self._fail(
            ResourceLimit(
                f"a frame started {self.limits.partial_frame_timeout:g} s ago is still "
                f"incomplete ({self._decoder.buffered} bytes)"
            )
        )

    def _cancel_stall_timer(self) -> None:
        if self._stall_timer is not None:
            self._stall_timer.cancel()
            self._stall_timer = None

    def _abort(self) -> None:
        if self._transport is not None:
            self._transport.abort()

    def eof_received(self) -> bool | None:
        return None  # close our side too

    def connection_lost(self, exc: Exception | None) -> None:
        self._transport = None
        self._cancel_stall_timer()
        if self._handshake_timer is not None:
            self._handshake_timer.cancel()
            self._handshake_timer = None
        self._budget.change(-self._held)
        self._held = 0
        reason = "end of file" if exc is None else str(exc) or type(exc).__name__
        if self._decoder.buffered:
            reason += f" ({self._decoder.buffered} bytes of an unfinished frame discarded)"
            if not self._failed:  # the peer left mid-frame: that frame is dropped, and counted
                self.stats.errors["TruncatedFrame"] += 1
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
        limits: StreamLimits = StreamLimits(),
        session_factory: SessionFactory | None = None,
    ) -> None:
        self.host = host
        self.port = port
        self.codec = MessageCodec(registry)
        self.stats = TransportStats()
        self.limits = limits
        self._session_factory = session_factory
        self.budget = PartialBudget(limits.max_partial_bytes)
        self.connections: set[StreamConnection] = set()
        self._on_message = on_message
        self._on_connect = on_connect
        self._on_disconnect = on_disconnect
        self._on_error = on_error
        self._server: asyncio.Server | None = None

    async def start(self) -> None:
        if self._server is not None:
            raise UsageError("server already started")
        sock = _listen_socket(self.host, self.port)
        self.port = sock.getsockname()[1]
        loop = asyncio.get_running_loop()
        self._server = await loop.create_server(self._make_connection, sock=sock)
        report.register(self.label, self.stats)

    @property
    def label(self) -> str:
        """How the transport stats name this socket: ``tcp:PORT``."""
        return f"tcp:{self.port}"

    def _make_connection(self) -> StreamConnection:
        return StreamConnection(
            self.codec,
            self.stats,
            self._on_message,
            lambda conn, error: self._on_error(error, conn.peer),
            self._opened,
            self._closed,
            self.limits,
            self.budget,
            None if self._session_factory is None else self._session_factory(),
        )

    def _opened(self, conn: StreamConnection) -> bool:
        if len(self.connections) >= self.limits.max_connections:
            error = ResourceLimit(
                f"connection refused: {self.limits.max_connections} connections already open"
            )
            self.stats.count_error(error)
            self._on_error(error, conn.peer)
            return False
        self.connections.add(conn)
        self.stats.connections += 1
        if self._on_connect is not None:
            self._on_connect(conn)
        return True

    def _closed(self, conn: StreamConnection, reason: str) -> None:
        if conn not in self.connections:
            return  # refused at the limit: never announced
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
        await asyncio.gather(*(conn.close_within() for conn in list(self.connections)))
        await self._server.wait_closed()
        self._server = None
        report.unregister(self.label, self.stats)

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
        limits: StreamLimits = StreamLimits(),
        session_factory: SessionFactory | None = None,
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
        self._limits = limits
        self._session_factory = session_factory
        self._conn: StreamConnection | None = None
        self._task: asyncio.Task[None] | None = None
        self._connected = asyncio.Event()

    @property
    def connected(self) -> bool:
        return self._conn is not None and self._conn.is_open

    def send(self, message: Message) -> None:
        """Send one message; raises NotConnected while there is no connection."""
        self.send_all((message,))

    def send_all(self, messages: Sequence[Message]) -> None:
        """Send several messages in order with one write (``StreamConnection.send_all``)."""
        if self._conn is None or not self._conn.is_open:
            raise NotConnected(f"not connected to {self.host}:{self.port}")
        self._conn.send_all(messages)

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
            with contextlib.suppress(asyncio.CancelledError):
                await self._conn.close_within()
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
                lambda _c: True,
                lambda _c, _r: None,
                self._limits,
                session=None if self._session_factory is None else self._session_factory(),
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
