"""Fault relays for the robustness drills: plain sockets on loopback, no special privileges.

``UdpRelay`` forwards each datagram it receives to one address (a broadcast address too),
dropping a seeded share of them: placed between the referee box and a team, one relay per
direction, it makes the team channel lossy as a crowded field's WLAN is. ``TcpDelayProxy``
forwards a TCP link both ways with a fixed delay on every chunk, in order: a slow robot link.

What each one decides is in ``LossPolicy``, free of I/O: the same seed drops the same
datagrams, so a drill can be repeated and its losses counted.
"""

from __future__ import annotations

import asyncio
import contextlib
import random
import socket
from dataclasses import dataclass, field

Address = tuple[str, int]


@dataclass
class LossPolicy:
    """Which datagrams to drop: each one independently with probability ``drop``."""

    drop: float = 0.0
    seed: int = 0
    _rng: random.Random = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not 0.0 <= self.drop <= 1.0:
            raise ValueError(f"drop is a probability in [0, 1], not {self.drop}")
        self._rng = random.Random(self.seed)

    def forward(self) -> bool:
        """Whether the next datagram goes through."""
        return self._rng.random() >= self.drop


@dataclass
class RelayStats:
    received: int = 0
    forwarded: int = 0
    dropped: int = 0


class _Forwarder(asyncio.DatagramProtocol):
    def __init__(self, relay: UdpRelay) -> None:
        self.relay = relay

    def datagram_received(self, data: bytes, addr: tuple[str | int, ...]) -> None:
        self.relay.received(data)


class UdpRelay:
    """Receive on ``listen``, send what the policy lets through to ``target``."""

    def __init__(self, listen: Address, target: Address, policy: LossPolicy) -> None:
        self.listen, self.target, self.policy = listen, target, policy
        self.stats = RelayStats()
        self._in: asyncio.DatagramTransport | None = None
        self._out: socket.socket | None = None

    async def start(self) -> None:
        loop = asyncio.get_running_loop()
        out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        out.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
        out.setblocking(False)
        out.bind(("127.0.0.1", 0))
        self._out = out
        self._in, _ = await loop.create_datagram_endpoint(
            lambda: _Forwarder(self), local_addr=self.listen
        )

    @property
    def port(self) -> int:
        """The port it listens on (useful with port 0)."""
        assert self._in is not None, "not started"
        return int(self._in.get_extra_info("sockname")[1])

    def received(self, data: bytes) -> None:
        self.stats.received += 1
        if not self.policy.forward():
            self.stats.dropped += 1
            return
        assert self._out is not None
        try:
            self._out.sendto(data, self.target)
        except OSError:  # a full buffer is a lost datagram, as on a real network
            self.stats.dropped += 1
            return
        self.stats.forwarded += 1

    def close(self) -> None:
        if self._in is not None:
            self._in.close()
            self._in = None
        if self._out is not None:
            self._out.close()
            self._out = None


class TcpDelayProxy:
    """Accept on ``listen``; for each client, connect to ``target`` and forward both ways, each
    chunk ``delay`` seconds after it arrived, in order. A side that closes closes the other."""

    def __init__(self, listen: Address, target: Address, delay: float) -> None:
        if delay < 0:
            raise ValueError(f"delay must be 0 or more, not {delay}")
        self.listen, self.target, self.delay = listen, target, delay
        self.connections = 0
        self._server: asyncio.Server | None = None
        self._tasks: set[asyncio.Task[None]] = set()

    async def start(self) -> None:
        self._server = await asyncio.start_server(self._client, *self.listen)

    async def cut(self) -> None:
        """Cut the link: stop listening and close every relayed connection (both sides see it
        closed; a client's reconnect is refused) until ``start`` listens again."""
        if self._server is not None:
            self._server.close()
            self._server = None
        for task in list(self._tasks):
            task.cancel()
        await asyncio.sleep(0)  # the cancelled pumps end; their connections close

    @property
    def port(self) -> int:
        assert self._server is not None, "not started"
        return int(self._server.sockets[0].getsockname()[1])

    async def _client(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        try:
            up_reader, up_writer = await asyncio.open_connection(*self.target)
        except OSError:
            writer.close()
            return
        self.connections += 1
        pumps = [
            asyncio.ensure_future(self._pump(reader, up_writer)),
            asyncio.ensure_future(self._pump(up_reader, writer)),
        ]
        self._tasks.update(pumps)
        try:
            await asyncio.wait(pumps, return_when=asyncio.FIRST_COMPLETED)
        finally:
            for task in pumps:
                task.cancel()
                self._tasks.discard(task)
            for w in (writer, up_writer):
                w.close()

    async def _pump(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        """Read chunks and write each one ``delay`` after it came, keeping their order."""
        loop = asyncio.get_running_loop()
        queue: asyncio.Queue[tuple[float, bytes]] = asyncio.Queue()

        async def write() -> None:
            while True:
                due, chunk = await queue.get()
                if not chunk:
                    return
                await asyncio.sleep(max(0.0, due - loop.time()))
                writer.write(chunk)
                await writer.drain()

        writing = asyncio.ensure_future(write())
        try:
            while True:
                chunk = await reader.read(65536)
                queue.put_nowait((loop.time() + self.delay, chunk))
                if not chunk:
                    break
            await writing
        finally:
            writing.cancel()

    async def close(self) -> None:
        if self._server is not None:
            self._server.close()
            for task in list(self._tasks):
                task.cancel()
            with contextlib.suppress(Exception):
                await self._server.wait_closed()
            self._server = None
