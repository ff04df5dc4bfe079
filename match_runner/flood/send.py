"""Sending the hostile frames: paced UDP datagrams, short TCP connections, stalling peers.

UDP on loopback: a burst of 100,000 datagrams would overflow the service's receive buffer,
so datagrams go in small batches and the next batch waits until the kernel shows the
socket's receive queue empty (the service has read everything); what the kernel dropped
anyway is read from ``/proc/net/udp`` and reported. TCP: the frames that cannot end a stream
(see :data:`~match_runner.flood.frames.STREAM_ENDING`) go back to back, and each connection
ends with one frame that breaks the stream or with a cut frame; the client half-closes and reads
until the service closes, so that the service has taken in every byte before the next
connection.
"""

from __future__ import annotations

import asyncio
import contextlib
import socket
import struct
import time
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field

from match_runner.flood.frames import (
    STREAM_ENDING,
    FrameMaker,
    Hostile,
    Kind,
    Prediction,
    predict_datagram,
    predict_stream,
)
from match_runner.flood.probe import udp_state
from wireformat.codec import MessageCodec

Progress = Callable[[int], None]


@dataclass
class Sent:
    """What was sent to one socket and what its service must count for it."""

    frames: Counter[str] = field(default_factory=Counter)  # by kind
    expected: Prediction = field(default_factory=Prediction)
    connections: int = 0
    kernel_drops: int = 0
    seconds: float = 0.0

    @property
    def total(self) -> int:
        return sum(self.frames.values())


async def flood_udp(
    maker: FrameMaker,
    codec: MessageCodec,
    host: str,
    port: int,
    count: int,
    progress: Progress,
    batch: int = 32,
) -> Sent:
    """``count`` hostile datagrams to ``host:port``, paced by the receive queue."""
    out = Sent()
    start = time.monotonic()
    before = udp_state(port)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((host, 0))
    sock.setblocking(False)
    try:
        for i, frame in enumerate(maker.frames(count), 1):
            out.expected.add(predict_datagram(codec, frame.data))
            out.frames[frame.kind.value] += 1
            while True:
                try:
                    sock.sendto(frame.data, (host, port))
                    break
                except BlockingIOError:
                    await asyncio.sleep(0.001)
            if i % batch == 0 or i == count:
                await _drained(port)
                progress(i)
    finally:
        sock.close()
    after = udp_state(port)
    if before is not None and after is not None:
        out.kernel_drops = after.drops - before.drops
    out.seconds = time.monotonic() - start
    return out


async def _drained(port: int, limit: float = 5.0) -> None:
    """Wait until the socket's receive queue is empty (at most ``limit`` seconds)."""
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        state = udp_state(port)
        if state is None or state.rx_queue == 0:
            return
        await asyncio.sleep(0.0005)


def stream_plans(maker: FrameMaker, count: int, per_connection: int) -> Iterator[list[Hostile]]:
    """Connections of at most ``per_connection`` frames: the in-stream kinds in turn, then one
    stream-ending kind in turn; ``count`` frames in all."""
    inner = [k for k in maker.kinds if k not in STREAM_ENDING]
    ending = [k for k in maker.kinds if k in STREAM_ENDING]
    left, i, j = count, 0, 0
    while left > 0:
        n = min(left, maker.rng.randint(1, per_connection))
        frames = []
        for _ in range(n - 1):
            frames.append(maker.make(inner[i % len(inner)]))
            i += 1
        frames.append(maker.make(ending[j % len(ending)]))
        j += 1
        left -= n
        yield frames


async def flood_tcp(
    maker: FrameMaker,
    host: str,
    port: int,
    count: int,
    progress: Progress,
    per_connection: int = 50,
    workers: int = 4,
    timeout: float = 10.0,
) -> Sent:
    """``count`` hostile frames to ``host:port`` over many short connections."""
    out = Sent()
    start = time.monotonic()
    codec = MessageCodec(maker.registry)
    plans = stream_plans(maker, count, per_connection)
    done = 0

    async def worker() -> None:
        nonlocal done
        for plan in plans:
            out.frames.update(frame.kind.value for frame in plan)
            data = b"".join(frame.data for frame in plan)
            out.expected.add(predict_stream(codec, [data]))
            await _one_connection(host, port, data, timeout)
            out.connections += 1
            done += len(plan)
            progress(done)

    await asyncio.gather(*(worker() for _ in range(workers)))
    out.seconds = time.monotonic() - start
    return out


def client_socket() -> socket.socket:
    """A non-blocking TCP socket with SO_REUSEADDR."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.setblocking(False)
    return sock


def reset(sock: socket.socket) -> None:
    """Close with a reset (SO_LINGER 0), not a FIN, which would leave the port in TIME_WAIT."""
    with contextlib.suppress(OSError):
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    sock.close()


#: the flood's own source address on loopback (see :func:`_one_connection`)
FLOOD_SOURCE = "127.0.0.2"


async def _one_connection(host: str, port: int, data: bytes, timeout: float) -> None:
    """Send ``data`` on a new connection, half-close, read until the service closes: then the
    service has taken in every byte. Closing first leaves the port in TIME_WAIT for a minute;
    the connections come from 127.0.0.2 with SO_REUSEADDR, so that the thousands of them do
    not block other programs binding 127.0.0.1 ports, or any address with SO_REUSEADDR.
    (A reset instead of the FIN would not leave TIME_WAIT, but the referee box, writing to
    the connection, can see the reset before it has read what came before it.)"""
    loop = asyncio.get_running_loop()
    sock = client_socket()
    if host == "127.0.0.1":
        sock.bind((FLOOD_SOURCE, 0))
    try:
        await asyncio.wait_for(loop.sock_connect(sock, (host, port)), timeout)
    except BaseException:
        sock.close()
        raise
    reader, writer = await asyncio.open_connection(sock=sock)
    try:
        writer.write(data)
        await writer.drain()
        writer.write_eof()
        async with asyncio.timeout(timeout):
            while await reader.read(65536):
                pass
    except OSError:  # reset by the service after a broken header: expected
        pass
    finally:
        writer.close()
        with contextlib.suppress(OSError):
            await writer.wait_closed()


@dataclass
class Stallers:
    """Peers that connect and stall: silent, half a header, or never reading."""

    sockets: list[tuple[str, socket.socket]] = field(default_factory=list)

    @property
    def counts(self) -> Counter[str]:
        return Counter(kind for kind, _ in self.sockets)

    @property
    def kinds(self) -> list[str]:
        """The kind of each staller, in the order they connected."""
        return [kind for kind, _ in self.sockets]

    def close(self) -> None:
        for _, sock in self.sockets:
            reset(sock)
        self.sockets.clear()


STALL_KINDS = ("silent", "half-header", "never-reads")
#: seconds a stalling peer's connect may take; one that does not connect is not a staller
STALL_CONNECT_TIMEOUT = 2.0


async def stall(host: str, port: int, count: int) -> Stallers:
    """Open ``count`` stalling connections, the kinds in turn, one after another."""
    out = Stallers()
    loop = asyncio.get_running_loop()
    for i in range(count):
        kind = STALL_KINDS[i % len(STALL_KINDS)]
        sock = client_socket()
        if kind == "never-reads":
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1024)
        try:
            await asyncio.wait_for(loop.sock_connect(sock, (host, port)), STALL_CONNECT_TIMEOUT)
            if kind == "half-header":
                await loop.sock_sendall(sock, bytes([2, 0, 0, 0]))
        except (OSError, TimeoutError):  # a full accept queue: the kernel retries for minutes
            sock.close()
            continue
        out.sockets.append((kind, sock))
    return out


def expected_stall_drops(kinds: Sequence[str], room: int) -> Prediction:
    """What a stream server with ``room`` free connection slots counts for the stallers that
    connected, of ``kinds`` in the order they connected: the ones over the cap are refused,
    the accepted half-header ones are dropped (timed out, or cut when closed)."""
    accepted = kinds[:room]
    half = sum(1 for kind in accepted if kind == "half-header")
    drops: Counter[str] = Counter()
    if len(kinds) > len(accepted):
        drops["ResourceLimit"] += len(kinds) - len(accepted)
    if half:
        drops["ResourceLimit|TruncatedFrame"] += half
    return Prediction(0, drops)


__all__ = ["Kind", "Sent", "Stallers", "expected_stall_drops", "flood_tcp", "flood_udp", "stall"]
